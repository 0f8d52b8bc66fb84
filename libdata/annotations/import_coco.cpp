// Importer: COCO JSON. A damaged image entry or annotation skips that image (its boxes would be
// incomplete); damage to the file's structure skips the file. timclr's extensions per image:
// `depth_file`, `sequence`, `tags` (written by the COCO exporter so that a round trip keeps them).
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "libdata/annotations/import_common.hpp"
#include "libdata/core/files.hpp"

namespace timclr::annotations {

namespace {

using nlohmann::json;

fs::path annotation_file(const ImportOptions& o) {
  if (o.annotations_dir.empty()) return o.root / "annotations.json";
  const fs::path p = import_detail::folder(o, o.annotations_dir, "");
  return p.extension() == ".json" ? p : p / "annotations.json";
}

const json& array_of(const json& doc, const char* key, const std::string& shown) {
  if (!doc.is_object()) fail({shown}, "$: a COCO file must be a JSON object");
  auto it = doc.find(key);
  if (it == doc.end() || !it->is_array()) fail({shown}, std::string("$.") + key + ": missing or not an array");
  return *it;
}

long integer(const json& j, const char* key, const std::string& shown, const std::string& path) {
  if (!j.is_object()) fail({shown}, path + ": must be an object");
  auto it = j.find(key);
  if (it == j.end() || !it->is_number_integer()) fail({shown}, path + "." + key + ": missing or not an integer");
  return it->get<long>();
}

std::string text(const json& j, const char* key, const std::string& shown, const std::string& path) {
  auto it = j.find(key);
  if (it == j.end() || !it->is_string()) fail({shown}, path + "." + key + ": missing or not a string");
  return it->get<std::string>();
}

void read_categories(const json& doc, const std::string& shown, Dataset& d) {
  const json& cats = array_of(doc, "categories", shown);
  for (std::size_t k = 0; k < cats.size(); ++k) {
    const std::string p = "categories[" + std::to_string(k) + "]";
    Category c;
    c.id = static_cast<int>(integer(cats[k], "id", shown, p));
    c.name = text(cats[k], "name", shown, p);
    if (c.id < 1) fail({shown}, p + ".id: must be >= 1");
    if (d.category(c.id)) fail({shown}, p + ".id: duplicate category id " + std::to_string(c.id));
    if (d.category_named(c.name)) fail({shown}, p + ".name: duplicate category name '" + c.name + "'");
    const std::string super = cats[k].value("supercategory", std::string());
    c.supercategory = super == "person" || super == "body-part" ? super : default_supercategory(c.name);
    d.categories.push_back(c);
  }
}

}  // namespace

ImportResult import_coco(const ImportOptions& o) {
  using namespace import_detail;
  ImportResult r;
  r.dataset.name = "coco";
  r.dataset.root = o.root;
  const fs::path file = annotation_file(o);
  const std::string shown = relative_to_root(o, file);
  const fs::path rgb_dir = folder(o, o.rgb_dir, "images"), depth_dir = folder(o, o.depth_dir, "depth");
  const auto lists = read_lists(o.root / "ImageSets", testset_tag);
  std::vector<Image> images;
  std::map<long, std::size_t> index_of;  // COCO image id → position in `images`
  std::map<long, std::vector<Annotation>> boxes;
  std::map<long, std::string> broken;  // COCO image id → first error
  for_each_file({file}, o, r.report, [&](const fs::path& path, const std::string&) {
    const json doc = read_json(path);
    read_categories(doc, shown, r.dataset);
    const json& imgs = array_of(doc, "images", shown);
    const json& anns = array_of(doc, "annotations", shown);
    for (std::size_t k = 0; k < imgs.size(); ++k) {
      const std::string p = "images[" + std::to_string(k) + "]";
      try {
        const long id = integer(imgs[k], "id", shown, p);
        if (index_of.count(id)) fail({shown}, p + ".id: duplicate image id " + std::to_string(id));
        Image im;
        const std::string name = text(imgs[k], "file_name", shown, p);
        im.rgb = image_path(o, rgb_dir, name, {shown});
        const std::string depth = imgs[k].value("depth_file", fs::path(name).replace_extension(".png").string());
        im.depth = image_path(o, depth_dir, depth, {shown});
        im.width = static_cast<int>(integer(imgs[k], "width", shown, p));
        im.height = static_cast<int>(integer(imgs[k], "height", shown, p));
        if (im.width <= 0 || im.height <= 0) fail({shown}, p + ": width and height must be > 0");
        const std::string stem = fs::path(name).stem().string();
        im.group = imgs[k].contains("sequence") ? text(imgs[k], "sequence", shown, p) : group_of_stem(stem);
        if (auto it = imgs[k].find("tags"); it != imgs[k].end() && it->is_array())
          for (const auto& t : *it)
            if (t.is_string()) im.tags.push_back(t.get<std::string>());
        if (auto l = lists.find(stem); l != lists.end())
          for (const auto& t : l->second)
            if (!im.has_tag(t)) im.tags.push_back(t);
        index_of[id] = images.size();
        images.push_back(std::move(im));
      } catch (const DataError& e) {
        r.report.skipped.push_back({shown, e.what()});
      } catch (const json::exception& e) {  // a value of the wrong type
        r.report.skipped.push_back({shown, shown + ": " + p + ": " + e.what()});
      }
    }
    std::set<long> ann_ids;
    for (std::size_t k = 0; k < anns.size(); ++k) {
      const std::string p = "annotations[" + std::to_string(k) + "]";
      long image_id = -1;
      try {
        image_id = integer(anns[k], "image_id", shown, p);
        const long id = integer(anns[k], "id", shown, p);
        if (id < 1) fail({shown}, p + ".id: must be >= 1 (pycocotools treats 0 as unmatched)");
        if (!ann_ids.insert(id).second) fail({shown}, p + ".id: duplicate annotation id " + std::to_string(id));
        auto at = index_of.find(image_id);
        if (at == index_of.end()) fail({shown}, p + ".image_id: no image with id " + std::to_string(image_id));
        Annotation b;
        b.category_id = static_cast<int>(integer(anns[k], "category_id", shown, p));
        if (!r.dataset.category(b.category_id))
          fail({shown}, p + ".category_id: no category with id " + std::to_string(b.category_id));
        const json& box = anns[k].contains("bbox") ? anns[k]["bbox"] : json();
        if (!box.is_array() || box.size() != 4 ||
            !std::all_of(box.begin(), box.end(), [](const json& v) { return v.is_number(); }))
          fail({shown}, p + ".bbox: must be 4 numbers [x, y, w, h]");
        b.x = box[0].get<double>(), b.y = box[1].get<double>(), b.w = box[2].get<double>(), b.h = box[3].get<double>();
        b.iscrowd = anns[k].value("iscrowd", 0) ? 1 : 0;
        if (auto d = anns[k].find("depth_m"); d != anns[k].end() && d->is_number() && d->get<double>() > 0)
          b.depth_m = d->get<double>();
        b.source_file = shown;
        place_box(b, images[at->second], o, Where(shown + ": " + p), r.report);
        boxes[image_id].push_back(b);
      } catch (const std::exception& e) {  // DataError, or a json::exception for a value of the wrong type
        const std::string why = dynamic_cast<const DataError*>(&e) ? e.what() : shown + ": " + p + ": " + e.what();
        if (index_of.count(image_id) && !broken.count(image_id))
          broken[image_id] = why;
        else if (!index_of.count(image_id))
          r.report.skipped.push_back({shown, why});
      }
    }
  });
  for (const auto& [id, why] : broken) r.report.skipped.push_back({shown, why + " (image skipped)"});
  for (const auto& [coco_id, at] : index_of) {
    if (broken.count(coco_id)) continue;
    Image im = images[at];
    try {
      const Size size = check_rgb(o, im.rgb, {shown});
      check_depth(o, im.depth, {shown});
      if (size.width && (size.width != im.width || size.height != im.height))
        fail({shown}, "image " + im.rgb + " is " + std::to_string(size.width) + "x" + std::to_string(size.height) +
                          ", the file says " + std::to_string(im.width) + "x" + std::to_string(im.height));
    } catch (const DataError& e) {
      r.report.skipped.push_back({shown, e.what()});
      continue;
    }
    im.id = static_cast<int>(r.dataset.images.size()) + 1;
    for (auto b : boxes[coco_id]) {
      b.id = static_cast<int>(r.dataset.annotations.size()) + 1;
      b.image_id = im.id;
      r.dataset.annotations.push_back(b);
    }
    r.dataset.images.push_back(std::move(im));
  }
  finish(r);
  return r;
}

}  // namespace timclr::annotations
