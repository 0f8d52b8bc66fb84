// The one table of exporters. Adding one = a file export_<format>.cpp + its row here.
#include <filesystem>

#include "libdata/annotations/formats/exporter.hpp"

namespace timclr::annotations {

namespace {

const char* placed(const ExportOptions& o) { return o.images == ExportOptions::Images::kCopy ? "copied" : "linked"; }

std::string coco(const Dataset& d, const fs::path& dir, const ExportOptions& o) {
  export_coco(d, dir, o);
  if (o.images == ExportOptions::Images::kNone)
    return "file_name relative to " + fs::absolute(d.root).lexically_normal().string();
  return std::string("images/ ") + placed(o) + "; file_name relative to images/";
}

std::string yolo(const Dataset& d, const fs::path& dir, const ExportOptions& o) {
  export_yolo(d, dir, o);
  return std::string("images/ ") + placed(o) + ", labels/, data.yaml";
}

}  // namespace

const std::vector<Exporter>& exporters() {
  static const std::vector<Exporter> table = {
      {"coco", "COCO JSON (annotations.json; pycocotools, detectron2, mmdetection)", nullptr, coco},
      {"yolo", "Ultralytics YOLO layout (images/, labels/, data.yaml)", "the YOLO layout pairs labels/ with images/",
       yolo},
  };
  return table;
}

const Exporter* find_exporter(const std::string& name) {
  for (const auto& e : exporters())
    if (name == e.name) return &e;
  return nullptr;
}

std::string exporter_names(const std::string& separator) {
  std::string names;
  for (const auto& e : exporters()) names += (names.empty() ? "" : separator) + std::string(e.name);
  return names;
}

}  // namespace timclr::annotations
