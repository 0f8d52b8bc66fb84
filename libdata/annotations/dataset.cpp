#include "libdata/annotations/dataset.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/image_header.hpp"
#include "libdata/core/json_fields.hpp"

namespace timclr::annotations {

using nlohmann::json;

std::string factor_text(const FactorValue& v) {
  if (const auto* text = std::get_if<std::string>(&v)) return *text;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", std::get<double>(v));
  std::string s = buf;
  s.erase(s.find_last_not_of('0') + 1);
  if (s.back() == '.') s.pop_back();
  return s;
}

const FactorValue* find_factor(const Factors& box, const Factors& image, const std::string& key) {
  if (auto it = box.find(key); it != box.end()) return &it->second;
  if (auto it = image.find(key); it != image.end()) return &it->second;
  return nullptr;
}

json factors_json(const Factors& f) {
  json out = json::object();
  for (const auto& [k, v] : f) {
    if (const auto* text = std::get_if<std::string>(&v))
      out[k] = *text;
    else
      out[k] = std::get<double>(v);
  }
  return out;
}

Factors factors_from_json(const json& obj, const std::string& file, const std::string& path) {
  if (!obj.is_object()) fail({file}, path + ": must be an object of factor: category or amount");
  Factors f;
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    if (it->is_string())
      f[it.key()] = it->get<std::string>();
    else if (it->is_number() && std::isfinite(it->get<double>()))
      f[it.key()] = it->get<double>();
    else
      fail({file}, path + "." + it.key() + ": must be a string or a finite number");
  }
  return f;
}

bool Image::has_tag(const std::string& tag) const { return std::find(tags.begin(), tags.end(), tag) != tags.end(); }

std::string Image::tag_value(const std::string& key) const {
  const std::string prefix = key + ":";
  for (const auto& t : tags)
    if (t.compare(0, prefix.size(), prefix) == 0) return t.substr(prefix.size());
  return {};
}

void Image::set_tag(const std::string& key, const std::string& value) {
  const std::string prefix = key + ":";
  tags.erase(std::remove_if(tags.begin(), tags.end(),
                            [&](const std::string& t) { return t.compare(0, prefix.size(), prefix) == 0; }),
             tags.end());
  if (!value.empty()) tags.push_back(prefix + value);
}

const Category* Dataset::category(int id) const {
  for (const auto& c : categories)
    if (c.id == id) return &c;
  return nullptr;
}

const Category* Dataset::category_named(const std::string& n) const {
  for (const auto& c : categories)
    if (c.name == n) return &c;
  return nullptr;
}

int Dataset::ensure_category(const std::string& n, const std::string& supercategory) {
  if (const auto* c = category_named(n)) return c->id;
  int id = 1;
  for (const auto& c : categories) id = std::max(id, c.id + 1);
  categories.push_back({id, n, supercategory.empty() ? default_supercategory(n) : supercategory, {}});
  return id;
}

int Dataset::next_image_id() const {
  int id = 1;
  for (const auto& i : images) id = std::max(id, i.id + 1);
  return id;
}

int Dataset::next_annotation_id() const {
  int id = 1;
  for (const auto& a : annotations) id = std::max(id, a.id + 1);
  return id;
}

int Dataset::add_image(Image image, std::vector<Annotation> boxes) {
  image.id = std::max(static_cast<int>(images.size()) + 1, images.empty() ? 1 : images.back().id + 1);
  for (auto& b : boxes) {
    b.image_id = image.id;
    add_annotation(std::move(b));
  }
  images.push_back(std::move(image));
  return images.back().id;
}

int Dataset::add_image_as(int id, Image image, std::vector<Annotation> boxes) {
  if (id < 1) fail("image id " + std::to_string(id) + ": must be >= 1");
  image.id = id;
  for (auto& b : boxes) {
    b.image_id = id;
    if (b.id < 1) {
      add_annotation(std::move(b));
    } else {
      annotations.push_back(std::move(b));
    }
  }
  images.push_back(std::move(image));
  return id;
}

int Dataset::add_annotation(Annotation box) {
  // size() + 1 for the sequential ids every generator and importer gives; past the last id
  // when a COCO import kept the source's (ascending) ids.
  box.id = std::max(static_cast<int>(annotations.size()) + 1, annotations.empty() ? 1 : annotations.back().id + 1);
  annotations.push_back(std::move(box));
  return annotations.back().id;
}

std::string default_supercategory(const std::string& class_name) {
  static const std::set<std::string> parts = {"arm", "foot", "hand", "head", "leg", "torso"};
  return parts.count(class_name) ? "body-part" : "person";
}

json to_json(const Dataset& d) {
  json out = {{"format_version", kFormatVersion}, {"name", d.name}, {"root", d.root.string()}};
  json cats = json::array(), imgs = json::array(), anns = json::array();
  for (const auto& c : d.categories) {
    json j = {{"id", c.id}, {"name", c.name}, {"supercategory", c.supercategory}};
    if (!c.source_supercategory.empty()) j["source_supercategory"] = c.source_supercategory;
    cats.push_back(std::move(j));
  }
  for (const auto& i : d.images) {
    json j = {{"id", i.id}, {"rgb", i.rgb}, {"width", i.width}, {"height", i.height}};
    if (!i.depth.empty()) j["depth"] = i.depth;
    if (!i.depth_jet.empty()) j["depth_jet"] = i.depth_jet;
    if (!i.file_name.empty()) j["file_name"] = i.file_name;
    j["group"] = i.group;
    j["tags"] = i.tags;
    if (!i.factors.empty()) j["factors"] = factors_json(i.factors);
    imgs.push_back(std::move(j));
  }
  for (const auto& a : d.annotations) {
    json j = {{"id", a.id},
              {"image_id", a.image_id},
              {"category_id", a.category_id},
              {"bbox", {a.x, a.y, a.w, a.h}},
              {"iscrowd", a.iscrowd}};
    if (a.area) j["area"] = *a.area;
    if (a.depth_m) j["depth_m"] = *a.depth_m;
    if (!a.factors.empty()) j["factors"] = factors_json(a.factors);
    if (!a.source_file.empty()) {
      j["source"] = {{"file", a.source_file}};
      if (a.source_line >= 0) j["source"]["line"] = a.source_line;
    }
    anns.push_back(std::move(j));
  }
  out["categories"] = std::move(cats);
  out["images"] = std::move(imgs);
  out["annotations"] = std::move(anns);
  return out;
}

namespace {

// Typed access to one JSON member with the JSON path in every error.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}
  const std::string& file() const { return file_; }
  [[noreturn]] void bad(const std::string& path, const std::string& what) const { fail({file_}, path + ": " + what); }
  const json& member(const json& obj, const std::string& path, const char* key) const {
    if (!obj.is_object()) bad(path, "must be an object");
    auto it = obj.find(key);
    if (it == obj.end()) bad(path, std::string("missing key '") + key + "'");
    return *it;
  }
  const json& array(const json& obj, const std::string& path, const char* key) const {
    const json& v = member(obj, path, key);
    if (!v.is_array()) bad(path + "." + key, "must be an array");
    return v;
  }
  std::string text(const json& obj, const std::string& path, const char* key, bool required = true) const {
    if (!required && (!obj.contains(key) || obj[key].is_null())) return {};
    const json& v = member(obj, path, key);
    if (!v.is_string()) bad(path + "." + key, "must be a string");
    return v.get<std::string>();
  }
  long integer(const json& obj, const std::string& path, const char* key) const {
    const json& v = member(obj, path, key);
    if (!v.is_number_integer()) bad(path + "." + key, "must be an integer");
    const auto n = integer_in(v, std::numeric_limits<long>::min(), std::numeric_limits<long>::max());
    if (!n) bad(path + "." + key, v.dump() + " is out of range for a 64-bit integer");
    return static_cast<long>(*n);
  }
  // An integer that must fit the int fields of the record (ids, sizes, flags).
  int int32(const json& obj, const std::string& path, const char* key) const {
    const long v = integer(obj, path, key);
    if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
      bad(path + "." + key, std::to_string(v) + " is out of range for a 32-bit integer");
    return static_cast<int>(v);
  }
  double number(const json& v, const std::string& path) const {
    if (!v.is_number()) bad(path, "must be a number");
    const double x = v.get<double>();
    if (!std::isfinite(x)) bad(path, "must be finite");
    return x;
  }

 private:
  std::string file_;
};

Image read_image(const Reader& r, const json& j, const std::string& p) {
  Image i;
  i.id = r.int32(j, p, "id");
  i.rgb = r.text(j, p, "rgb");
  i.depth = r.text(j, p, "depth", false);
  i.depth_jet = r.text(j, p, "depth_jet", false);
  i.file_name = r.text(j, p, "file_name", false);
  i.width = r.int32(j, p, "width");
  i.height = r.int32(j, p, "height");
  i.group = r.text(j, p, "group", false);
  if (j.contains("tags")) {
    const json& tags = r.array(j, p, "tags");
    for (std::size_t k = 0; k < tags.size(); ++k) {
      if (!tags[k].is_string()) r.bad(p + ".tags[" + std::to_string(k) + "]", "must be a string");
      i.tags.push_back(tags[k].get<std::string>());
    }
  }
  if (j.contains("factors")) i.factors = factors_from_json(j["factors"], r.file(), p + ".factors");
  return i;
}

Annotation read_annotation(const Reader& r, const json& j, const std::string& p) {
  Annotation a;
  a.id = r.int32(j, p, "id");
  a.image_id = r.int32(j, p, "image_id");
  a.category_id = r.int32(j, p, "category_id");
  const json& box = r.array(j, p, "bbox");
  if (box.size() != 4) r.bad(p + ".bbox", "must hold 4 numbers [x, y, w, h]");
  a.x = r.number(box[0], p + ".bbox[0]");
  a.y = r.number(box[1], p + ".bbox[1]");
  a.w = r.number(box[2], p + ".bbox[2]");
  a.h = r.number(box[3], p + ".bbox[3]");
  if (j.contains("iscrowd")) a.iscrowd = r.int32(j, p, "iscrowd");
  if (j.contains("depth_m") && !j["depth_m"].is_null()) a.depth_m = r.number(j["depth_m"], p + ".depth_m");
  if (j.contains("area") && !j["area"].is_null()) a.area = r.number(j["area"], p + ".area");
  if (j.contains("factors")) a.factors = factors_from_json(j["factors"], r.file(), p + ".factors");
  if (j.contains("source")) {
    const json& s = j["source"];
    a.source_file = r.text(s, p + ".source", "file", false);
    if (s.contains("line")) a.source_line = r.integer(s, p + ".source", "line");
  }
  return a;
}

}  // namespace

Dataset from_json(const json& v, const std::string& file) {
  Reader r(file);
  if (!v.is_object()) r.bad("$", "a dataset must be a JSON object");
  const long version = r.integer(v, "$", "format_version");
  if (version != kFormatVersion)
    r.bad("format_version",
          std::to_string(version) + " is not supported (this timclr reads " + std::to_string(kFormatVersion) + ")");
  Dataset d;
  d.name = r.text(v, "$", "name");
  d.root = r.text(v, "$", "root", false);
  const json& cats = r.array(v, "$", "categories");
  for (std::size_t k = 0; k < cats.size(); ++k) {
    const std::string p = "categories[" + std::to_string(k) + "]";
    Category c;
    c.id = r.int32(cats[k], p, "id");
    c.name = r.text(cats[k], p, "name");
    c.supercategory = r.text(cats[k], p, "supercategory");
    c.source_supercategory = r.text(cats[k], p, "source_supercategory", false);
    d.categories.push_back(std::move(c));
  }
  const json& imgs = r.array(v, "$", "images");
  for (std::size_t k = 0; k < imgs.size(); ++k)
    d.images.push_back(read_image(r, imgs[k], "images[" + std::to_string(k) + "]"));
  const json& anns = r.array(v, "$", "annotations");
  for (std::size_t k = 0; k < anns.size(); ++k)
    d.annotations.push_back(read_annotation(r, anns[k], "annotations[" + std::to_string(k) + "]"));
  validate(d, file);
  return d;
}

void validate(const Dataset& d, const std::string& file) {
  Reader r(file);
  std::unordered_set<int> cat_ids;
  std::unordered_set<std::string> cat_names;
  for (std::size_t k = 0; k < d.categories.size(); ++k) {
    const auto& c = d.categories[k];
    const std::string p = "categories[" + std::to_string(k) + "]";
    if (c.id < 1) r.bad(p + ".id", "must be >= 1");
    if (!cat_ids.insert(c.id).second) r.bad(p + ".id", "duplicate category id " + std::to_string(c.id));
    if (c.name.empty()) r.bad(p + ".name", "must not be empty");
    if (!cat_names.insert(c.name).second) r.bad(p + ".name", "duplicate category name '" + c.name + "'");
    if (c.supercategory != "person" && c.supercategory != "body-part")
      r.bad(p + ".supercategory", "must be \"person\" or \"body-part\", not \"" + c.supercategory + "\"");
  }
  std::unordered_map<int, const Image*> images;
  for (std::size_t k = 0; k < d.images.size(); ++k) {
    const auto& i = d.images[k];
    const std::string p = "images[" + std::to_string(k) + "]";
    if (i.id < 1) r.bad(p + ".id", "must be >= 1");
    if (!images.emplace(i.id, &i).second) r.bad(p + ".id", "duplicate image id " + std::to_string(i.id));
    if (i.width <= 0) r.bad(p + ".width", "must be > 0");
    if (i.height <= 0) r.bad(p + ".height", "must be > 0");
    if (i.width > 0 && i.height > 0 && !plausible_image_size(i.width, i.height))
      r.bad(p + ".width", std::to_string(i.width) + "x" + std::to_string(i.height) + " is more than timclr reads (" +
                              std::to_string(kMaxImageSide) + " per side, " + std::to_string(kMaxImagePixels) +
                              " pixels)");
    if (!stays_inside_root(i.rgb)) r.bad(p + ".rgb", "'" + i.rgb + "' must be a relative path inside the root");
    if (!i.depth.empty() && !stays_inside_root(i.depth))
      r.bad(p + ".depth", "'" + i.depth + "' must be a relative path inside the root");
    if (!i.depth_jet.empty() && !stays_inside_root(i.depth_jet))
      r.bad(p + ".depth_jet", "'" + i.depth_jet + "' must be a relative path inside the root");
  }
  std::unordered_set<int> ann_ids;
  for (std::size_t k = 0; k < d.annotations.size(); ++k) {
    const auto& a = d.annotations[k];
    const std::string p = "annotations[" + std::to_string(k) + "]";
    if (a.id < 1) r.bad(p + ".id", "must be >= 1 (pycocotools treats 0 as unmatched)");
    if (!ann_ids.insert(a.id).second) r.bad(p + ".id", "duplicate annotation id " + std::to_string(a.id));
    auto img = images.find(a.image_id);
    if (img == images.end()) r.bad(p + ".image_id", "no image with id " + std::to_string(a.image_id));
    if (!cat_ids.count(a.category_id))
      r.bad(p + ".category_id", "no category with id " + std::to_string(a.category_id));
    if (!(a.w > 0)) r.bad(p + ".bbox", "width must be > 0");
    if (!(a.h > 0)) r.bad(p + ".bbox", "height must be > 0");
    // Half a pixel of slack: exporters round, and VOC's 1-based corners land on the border.
    const Image& im = *img->second;
    if (a.x < -0.5 || a.y < -0.5 || a.x + a.w > im.width + 0.5 || a.y + a.h > im.height + 0.5)
      r.bad(p + ".bbox",
            "box lies outside its " + std::to_string(im.width) + "x" + std::to_string(im.height) + " image");
    if (a.iscrowd != 0 && a.iscrowd != 1) r.bad(p + ".iscrowd", "must be 0 or 1");
    if (a.depth_m && !(*a.depth_m > 0)) r.bad(p + ".depth_m", "must be > 0 (leave it out when unknown)");
    if (a.area && !(*a.area >= 0 && std::isfinite(*a.area))) r.bad(p + ".area", "must be a finite number >= 0");
  }
}

Dataset read_dataset(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec))
    fail({path.string()},
         "is a folder; a unified dataset is the JSON file `timclr labels import --format FORMAT --root FOLDER --out "
         "dataset.json` writes");
  Dataset d = from_json(read_json(path), path.string());
  const fs::path base = path.has_parent_path() ? path.parent_path() : fs::path(".");
  d.root = fs::absolute(d.root.empty() ? base : (d.root.is_absolute() ? d.root : base / d.root)).lexically_normal();
  return d;
}

void write_dataset(const fs::path& path, const Dataset& dataset) {
  validate(dataset, path.string());
  Dataset copy = dataset;
  const fs::path base = fs::absolute(path.has_parent_path() ? path.parent_path() : fs::path(".")).lexically_normal();
  const fs::path root = fs::absolute(dataset.root.empty() ? base : dataset.root).lexically_normal();
  fs::path rel = root.lexically_relative(base);
  copy.root = rel.empty() ? root : rel;
  write_json_atomic(path, to_json(copy));
}

}  // namespace timclr::annotations
