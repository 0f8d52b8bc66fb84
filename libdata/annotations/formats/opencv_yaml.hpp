#pragma once
// The per-frame annotation files of MA and IOD: OpenCV FileStorage YAML ("%YAML:1.0" header,
// `annotation: {filename, size: {width, height}, object: [{name, bndbox: {...}}]}`).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace timclr::annotations {

struct FrameObject {
  std::string name;
  double xmin = 0, ymin = 0, xmax = 0, ymax = 0;  // pixel edges: the box is [xmin, xmax) x [ymin, ymax)
  std::optional<double> depth_m;                  // absent when the file says -1 (unknown)
  long line = -1;                                 // 1-based line of the object in the file, when found
};

struct FrameAnnotation {
  std::string filename;  // image file name as written in the file (may be empty)
  int width = 0, height = 0;
  std::vector<FrameObject> objects;  // empty when the file has no `object` key
};

// The exact text OpenCV's FileStorage writes for `a` (3-space indents, quoted file names,
// "%.16e" depths, "-1" for unknown depth, no `object` key when there are no objects).
std::string write_opencv_annotation(const FrameAnnotation& a);

// Parses one file with cv::FileStorage. DataError naming the file (and line where known) when
// the bytes are not UTF-8, the YAML does not parse, or a key is missing or of the wrong type.
FrameAnnotation read_opencv_annotation(const std::filesystem::path& file, const std::string& shown_name);

// Byte offset of the first invalid UTF-8 sequence in `text`, or npos when it is valid.
std::size_t first_invalid_utf8(const std::string& text);

}  // namespace timclr::annotations
