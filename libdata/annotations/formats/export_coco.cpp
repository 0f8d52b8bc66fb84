// Exporter: COCO JSON, following pycocotools' rules (ids >= 1, area = w*h): 1..N, or an imported COCO set's own.
#include <map>
#include <optional>

#include <nlohmann/json.hpp>

#include "libdata/annotations/formats/export_images.hpp"
#include "libdata/annotations/formats/exporter.hpp"
#include "libdata/core/files.hpp"

namespace timclr::annotations {

namespace {

// A depth path (dataset-relative) as seen from `folder` (dataset-relative).
std::string relative_depth(const std::string& depth, const std::string& folder) {
  return folder.empty() ? depth : fs::path(depth).lexically_relative(folder).generic_string();
}

// The folder (dataset-relative, "" for the root) that every image's source file_name is
// relative to, when there is one: then file_name is written as the source had it.
std::optional<std::string> common_name_folder(const Dataset& d) {
  std::optional<std::string> folder;
  for (const auto& im : d.images) {
    if (im.file_name.empty()) return std::nullopt;
    const fs::path rgb = fs::path(im.rgb).lexically_normal(), name = fs::path(im.file_name).lexically_normal();
    const std::string r = rgb.generic_string(), n = name.generic_string();
    if (r.size() < n.size() || r.compare(r.size() - n.size(), n.size(), n) != 0) return std::nullopt;
    std::string prefix = r.substr(0, r.size() - n.size());
    if (!prefix.empty() && prefix.back() != '/') return std::nullopt;
    if (!prefix.empty()) prefix.pop_back();
    if (folder && *folder != prefix) return std::nullopt;
    folder = prefix;
  }
  return folder;
}

}  // namespace

fs::path export_coco(const Dataset& d, const fs::path& dir, const ExportOptions& options) {
  using nlohmann::json;
  json images = json::array(), annotations = json::array(), categories = json::array();
  // A set imported from COCO (every image has its source file_name under one folder) keeps its
  // ids and names, those its own results and ground truth use; images_root then points at that
  // folder. Any other set is numbered 1..N densely, as before (validated ids are >= 1 anyway).
  const auto name_folder = common_name_folder(d);
  const bool source_ids = name_folder.has_value();
  std::map<int, int> image_id, category_id;
  for (const auto& c : d.categories) {
    category_id[c.id] = source_ids ? c.id : static_cast<int>(categories.size()) + 1;
    categories.push_back(
        {{"id", category_id[c.id]},
         {"name", c.name},
         {"supercategory", c.source_supercategory.empty() ? c.supercategory : c.source_supercategory}});
  }
  for (const auto& im : d.images) {
    image_id[im.id] = source_ids ? im.id : static_cast<int>(images.size()) + 1;
    json j = {{"id", image_id[im.id]},
              {"file_name", name_folder ? im.file_name : im.rgb},
              {"width", im.width},
              {"height", im.height}};
    if (!im.depth.empty()) j["depth_file"] = name_folder ? relative_depth(im.depth, *name_folder) : im.depth;
    j["sequence"] = im.group;
    j["tags"] = im.tags;
    images.push_back(std::move(j));
  }
  for (const auto& a : d.annotations) {
    json j = {{"id", source_ids ? a.id : static_cast<int>(annotations.size()) + 1},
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
  const std::string sub = name_folder && !name_folder->empty() ? "/" + *name_folder : std::string();
  std::string images_root = source_root.string() + sub;
  if (options.images != ExportOptions::Images::kNone) {
    const fs::path images_dir = dir / "images", temp = partial_path(images_dir);
    fs::remove_all(temp);
    fs::create_directories(temp);
    for (const auto& im : d.images)
      for (const std::string* p : {&im.rgb, &im.depth})
        if (!p->empty()) export_detail::place_image(d.root / *p, temp / *p, options.images);
    export_detail::publish_folder(temp, images_dir);
    images_root = "images" + sub;
  }
  fs::path out = dir / "annotations.json";  // not const: returned by move
  write_json_atomic(
      out,
      {{"info",
        {{"description", d.name},
         {"root", source_root.string()},
         {"images_root", images_root},
         {"images_root_note", options.images != ExportOptions::Images::kNone
                                  ? "file_name and depth_file are relative to " + images_root + "/ beside this file"
                                  : std::string("file_name and depth_file are relative to this folder")}}},
       {"licenses", json::array()},
       {"images", std::move(images)},
       {"annotations", std::move(annotations)},
       {"categories", std::move(categories)}});
  return out;
}

}  // namespace timclr::annotations
