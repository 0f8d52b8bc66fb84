#pragma once
// The import loop shared by MA and IOD, whose per-frame OpenCV YAML files differ only in
// folders, class names, list files and (IOD) full-HD coordinates.
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "libdata/annotations/formats/importer.hpp"

namespace timclr::annotations::import_detail {

struct FrameFormat {
  std::string name;                   // "ma", "iod"
  std::vector<std::string> rgb_dirs;  // first one present is used (unless overridden)
  std::string depth_dir;
  std::map<std::string, std::string> jet_dir_for_rgb;          // rgb folder → depth-jet folder
  std::vector<std::string> annotation_dirs;                    // all present ones are read
  std::vector<std::string> classes;                            // fixed category list, ids 1..n in this order
  std::map<std::string, std::string> aliases;                  // old name → class
  bool full_hd_coordinates = false;                            // file coordinates are 1920x1080 whatever the image
  std::map<std::string, std::pair<int, int>> size_of_rgb_dir;  // sizes when images are not opened
  // List name → tag ("" = ignore); a "group:<g>" tag sets the frame's group instead.
  std::function<std::string(const std::string&)> list_tag;
};

ImportResult import_frames(const ImportOptions& options, const FrameFormat& format);

}  // namespace timclr::annotations::import_detail
