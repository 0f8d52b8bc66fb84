// Exporter: COCO JSON, following pycocotools' rules (ids from 1, area = w*h).
#include <nlohmann/json.hpp>

#include "libdata/annotations/formats/export_images.hpp"
#include "libdata/annotations/formats/exporter.hpp"
#include "libdata/core/files.hpp"

namespace timclr::annotations {

fs::path export_coco(const Dataset& d, const fs::path& dir, const ExportOptions& options) {
  using nlohmann::json;
  json images = json::array(), annotations = json::array(), categories = json::array();
  // Our ids are already >= 1 (validated), but renumbering keeps exported files dense.
  std::map<int, int> image_id, category_id;
  for (const auto& c : d.categories) {
    category_id[c.id] = static_cast<int>(categories.size()) + 1;
    categories.push_back({{"id", category_id[c.id]}, {"name", c.name}, {"supercategory", c.supercategory}});
  }
  for (const auto& im : d.images) {
    image_id[im.id] = static_cast<int>(images.size()) + 1;
    json j = {{"id", image_id[im.id]}, {"file_name", im.rgb}, {"width", im.width}, {"height", im.height}};
    if (!im.depth.empty()) j["depth_file"] = im.depth;
    j["sequence"] = im.group;
    j["tags"] = im.tags;
    images.push_back(std::move(j));
  }
  for (const auto& a : d.annotations) {
    json j = {{"id", static_cast<int>(annotations.size()) + 1},
              {"image_id", image_id.at(a.image_id)},
              {"category_id", category_id.at(a.category_id)},
              {"bbox", {a.x, a.y, a.w, a.h}},
              {"area", a.area.value_or(a.w * a.h)},
              {"iscrowd", a.iscrowd}};
    if (a.depth_m) j["depth_m"] = *a.depth_m;
    annotations.push_back(std::move(j));
  }
  // The images are mirrored at their dataset-relative paths, so file_name stays as it is and
  // resolves against info.images_root (what detectron2 and mmdetection call the image root).
  const fs::path source_root = fs::absolute(d.root).lexically_normal();
  std::string images_root = source_root.string();
  if (options.images != ExportOptions::Images::kNone) {
    const fs::path images_dir = dir / "images", temp = partial_path(images_dir);
    fs::remove_all(temp);
    fs::create_directories(temp);
    for (const auto& im : d.images)
      for (const std::string* p : {&im.rgb, &im.depth})
        if (!p->empty()) export_detail::place_image(d.root / *p, temp / *p, options.images);
    export_detail::publish_folder(temp, images_dir);
    images_root = "images";
  }
  fs::path out = dir / "annotations.json";  // not const: returned by move
  write_json_atomic(
      out, {{"info",
             {{"description", d.name},
              {"root", source_root.string()},
              {"images_root", images_root},
              {"images_root_note", images_root == "images" ? "file_name and depth_file are relative to images/ beside "
                                                             "this file"
                                                           : "file_name and depth_file are relative to this folder"}}},
            {"licenses", json::array()},
            {"images", std::move(images)},
            {"annotations", std::move(annotations)},
            {"categories", std::move(categories)}});
  return out;
}

}  // namespace timclr::annotations
