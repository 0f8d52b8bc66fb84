#pragma once
// Exporters to what the rest of the field reads, in the layouts their trainers open unaided: one
// file per format, one table naming them all (exporters.cpp). Every folder is written under a
// temporary name and renamed whole when complete.
#include <string>
#include <vector>

#include "libdata/annotations/dataset.hpp"

namespace timclr::annotations {

struct ExportOptions {
  // How the images reach the export's images/ folder: symbolic links to the source files
  // (absolute targets; nothing copied), copies (the export stands alone), or not at all
  // (COCO only: file_name then resolves against the source root named in the output).
  enum class Images { kLink, kCopy, kNone };
  Images images = Images::kLink;
};

// <dir>/annotations.json: COCO with ids from 1, area = w*h, iscrowd 0/1, categories from 1,
// plus timclr's `sequence` and `tags` per image and `depth_file` beside `file_name`. Both paths
// keep their place relative to the dataset root; the images are mirrored under <dir>/images/
// (links or copies) and `info.images_root` names the folder they resolve against: "images"
// (relative to annotations.json) or, with Images::kNone, the absolute source root.
// `info.root` always holds the absolute source root. Returns the file written.
fs::path export_coco(const Dataset& dataset, const fs::path& dir, const ExportOptions& options = {});

// The Ultralytics / darknet layout: <dir>/images/<split>/<stem>.<ext> (links or copies of the
// RGB images), <dir>/labels/<split>/<stem>.txt ("class cx cy w h", normalised, %.6f; an empty
// file for an image without boxes), <dir>/depth/<split>/<stem>.png for images with depth,
// <dir>/classes.txt and <dir>/data.yaml (path, one key per split, names). <split> is the
// image's "split:" tag; when no image has one, the folders are flat (images/<stem>.<ext>), and
// untagged images of a split dataset go to "unsplit". So every image path with /images/
// replaced by /labels/ and its extension by .txt names its label file. DataError when two
// images of one split share a file stem, or with Images::kNone (the layout needs images/).
void export_yolo(const Dataset& dataset, const fs::path& dir, const ExportOptions& options = {});

// Writes the export into `dir` and returns what it wrote and how its paths resolve, in a few
// words ("images/ linked, labels/, data.yaml").
using ExportFunction = std::string (*)(const Dataset& dataset, const fs::path& dir, const ExportOptions& options);

struct Exporter {
  const char* name;
  const char* summary;       // one line: what the layout is and who reads it
  const char* needs_images;  // why Images::kNone is refused (nullptr: the layout can do without images/)
  ExportFunction run;
};

// coco, yolo.
const std::vector<Exporter>& exporters();
// nullptr when `name` is not one.
const Exporter* find_exporter(const std::string& name);
// The names joined by `separator`, in table order ("coco, yolo").
std::string exporter_names(const std::string& separator = ", ");

}  // namespace timclr::annotations
