#pragma once
// Importers: one file per source format, one table naming them all (importers.cpp). Each reads a
// dataset tree into the unified record, recording per-file errors and going on.
#include <cstddef>
#include <string>
#include <vector>

#include "libdata/annotations/dataset.hpp"

namespace timclr::annotations {

struct ImportOptions {
  fs::path root;                                    // dataset root; every path must stay inside
  std::string rgb_dir, depth_dir, annotations_dir;  // empty = the format's default folder
  bool strict = false;                              // boxes outside the image reject the file instead of being clipped
  bool check_images = true;                         // open image headers: file exists, size, depth is 16-bit grey
};

struct SkippedFile {
  std::string file;    // relative to the root
  std::string reason;  // the DataError message, naming file and line
};

struct ImportReport {
  std::size_t files = 0;  // annotation files (or COCO images) looked at
  std::size_t images = 0, boxes = 0, clipped = 0;
  std::vector<SkippedFile> skipped;
  std::vector<std::string> notes;     // facts the user must know (IOD rescaling, renamed classes)
  std::vector<std::string> warnings;  // clipped boxes, one line each
  // "imported N images, M boxes; skipped K files: ..." with one line per distinct reason.
  std::string summary() const;
};

struct ImportResult {
  Dataset dataset;
  ImportReport report;
};

using ImportFunction = ImportResult (*)(const ImportOptions&);

struct Importer {
  const char* name;
  const char* summary;
  ImportFunction run;
  const char* layout;  // the default files and folders under the root (what --rgb-dir etc. replace)
};

// ma, iod, voc, yolo, coco.
const std::vector<Importer>& importers();
// DataError listing the known formats when `name` is not one.
const Importer& find_importer(const std::string& name);

ImportResult import_ma(const ImportOptions& options);
ImportResult import_iod(const ImportOptions& options);
ImportResult import_voc(const ImportOptions& options);
ImportResult import_yolo(const ImportOptions& options);
ImportResult import_coco(const ImportOptions& options);

}  // namespace timclr::annotations
