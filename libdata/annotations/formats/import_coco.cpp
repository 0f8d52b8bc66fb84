// Importer: COCO JSON. A damaged image entry or annotation skips that image (its boxes would be
// incomplete); damage to the file's structure skips the file. timclr's extensions per image:
// `depth_file`, `sequence`, `tags` (written by the COCO exporter so that a round trip keeps them).
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "libdata/annotations/formats/import_common.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/json_fields.hpp"

namespace timclr::annotations {

namespace {

using nlohmann::json;

// --annotations is relative to --root (or absolute); one that is not there but would be from the
// working directory says so.
fs::path annotation_file(const ImportOptions& o) {
  if (o.annotations_dir.empty()) return o.root / "annotations.json";
  const fs::path p = import_detail::folder(o, o.annotations_dir, "");
  const fs::path file = p.extension() == ".json" ? p : p / "annotations.json";
  std::error_code ec;
  if (!fs::exists(file, ec) && !fs::path(o.annotations_dir).is_absolute() && fs::exists(o.annotations_dir, ec))
    fail({file.string()}, "not found: --annotations is taken relative to --root (" + o.root.string() + "); '" +
                              o.annotations_dir + "' is there from the working directory, so give it as " +
                              fs::absolute(o.annotations_dir).lexically_normal().string() + " or relative to the root");
  return file;
}

const json& array_of(const json& doc, const char* key, const std::string& shown) {
  if (!doc.is_object()) fail({shown}, "$: a COCO file must be a JSON object");
  auto it = doc.find(key);
  if (it == doc.end() || !it->is_array()) fail({shown}, std::string("$.") + key + ": missing or not an array");
  return *it;
}

// An integer member within [lo, hi]. Values beyond it are errors, not wrapped: a width of
// 2^32 + 1 must not become 1, nor a category id 2^32 + 1 category 1.
long integer(const json& j, const char* key, const std::string& shown, const std::string& path,
             long lo = std::numeric_limits<long>::min(), long hi = std::numeric_limits<long>::max()) {
  if (!j.is_object()) fail({shown}, path + ": must be an object");
  auto it = j.find(key);
  if (it == j.end() || !it->is_number_integer()) fail({shown}, path + "." + key + ": missing or not an integer");
  const auto n = integer_in(*it, lo, hi);
  if (!n)
    fail({shown}, path + "." + key + ": " + it->dump() + " is out of range [" + std::to_string(lo) + ", " +
                      std::to_string(hi) + "]");
  return static_cast<long>(*n);
}

// An int-sized member (ids, sizes): the range of the field it is stored in.
int int_member(const json& j, const char* key, const std::string& shown, const std::string& path) {
  return static_cast<int>(
      integer(j, key, shown, path, std::numeric_limits<int>::min(), std::numeric_limits<int>::max()));
}

// COCO's iscrowd flag: 0 or 1 (or a JSON boolean); absent means 0.
int crowd_flag(const json& j, const std::string& shown, const std::string& path) {
  auto it = j.find("iscrowd");
  if (it == j.end()) return 0;
  if (it->is_boolean()) return it->get<bool>() ? 1 : 0;
  return static_cast<int>(integer(j, "iscrowd", shown, path, 0, 1));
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
    c.id = int_member(cats[k], "id", shown, p);
    c.name = text(cats[k], "name", shown, p);
    if (c.id < 1) fail({shown}, p + ".id: must be >= 1");
    if (d.category(c.id)) fail({shown}, p + ".id: duplicate category id " + std::to_string(c.id));
    if (d.category_named(c.name)) fail({shown}, p + ".name: duplicate category name '" + c.name + "'");
    const std::string super = cats[k].value("supercategory", std::string());
    // The schema's own field says what the class is to this tool; the source's word is kept for export.
    c.supercategory = super == "person" || super == "body-part" ? super : default_supercategory(c.name);
    c.source_supercategory = super;
    d.categories.push_back(c);
  }
}

// One COCO file being read: images first, then annotations, then the checked images with
// their boxes. A damaged entry skips its image; the rest goes on.
class CocoReader {
 public:
  CocoReader(const ImportOptions& o, ImportResult& r)
      : o_(o),
        r_(r),
        shown_(import_detail::relative_to_root(o, annotation_file(o))),
        rgb_dir_(import_detail::folder(o, o.rgb_dir, "images")),
        depth_dir_(import_detail::folder(o, o.depth_dir, "depth")),
        lists_(import_detail::read_lists(o.root / "ImageSets", import_detail::testset_tag)) {}

  void read(const json& doc) {
    read_categories(doc, shown_, r_.dataset);
    const json& images = array_of(doc, "images", shown_);
    const json& annotations = array_of(doc, "annotations", shown_);
    for (std::size_t k = 0; k < images.size(); ++k) {
      const std::string p = "images[" + std::to_string(k) + "]";
      try {
        read_image(images[k], p);
      } catch (const DataError& e) {
        r_.report.skipped.push_back({shown_, e.what()});
      } catch (const json::exception& e) {  // a value of the wrong type
        r_.report.skipped.push_back({shown_, shown_ + ": " + p + ": " + e.what()});
      }
    }
    for (std::size_t k = 0; k < annotations.size(); ++k) {
      const std::string p = "annotations[" + std::to_string(k) + "]";
      long image_id = -1;
      try {
        read_annotation(annotations[k], p, image_id);
      } catch (const DataError& e) {
        skip_annotation(image_id, e.what());
      } catch (const json::exception& e) {  // a value of the wrong type
        skip_annotation(image_id, shown_ + ": " + p + ": " + e.what());
      }
    }
  }

  // Adds the images whose entries and boxes all read, after checking their files.
  void assemble() {
    for (const auto& [id, why] : broken_) r_.report.skipped.push_back({shown_, why + " (image skipped)"});
    // The source's image and box ids are kept, so that results and ground truth written by
    // others name the same images; ids below 1 (which our records do not take) renumber all.
    const bool keep_ids = index_of_.empty() || (index_of_.begin()->first >= 1 &&
                                                index_of_.rbegin()->first <= std::numeric_limits<int>::max());
    if (!keep_ids)
      r_.report.notes.push_back(shown_ +
                                ": image ids renumbered 1..N in id order (the file has ids below 1, which "
                                "timclr's records do not take); file names are kept");
    for (const auto& [coco_id, at] : index_of_) {
      if (broken_.count(coco_id)) continue;
      Image im = images_[at];
      try {
        check_files(im);
      } catch (const DataError& e) {
        r_.report.skipped.push_back({shown_, e.what()});
        continue;
      }
      if (keep_ids) {
        r_.dataset.add_image_as(static_cast<int>(coco_id), std::move(im), boxes_[coco_id]);
      } else {
        auto boxes = boxes_[coco_id];
        for (auto& b : boxes) b.id = 0;
        r_.dataset.add_image(std::move(im), std::move(boxes));
      }
    }
  }

 private:
  // A bad box skips its image; a box of an unknown image is skipped alone.
  void skip_annotation(long image_id, const std::string& why) {
    if (!index_of_.count(image_id))
      r_.report.skipped.push_back({shown_, why});
    else if (!broken_.count(image_id))
      broken_[image_id] = why;
  }

  void read_image(const json& j, const std::string& p) {
    using namespace import_detail;
    const long id = integer(j, "id", shown_, p);
    if (index_of_.count(id)) fail({shown_}, p + ".id: duplicate image id " + std::to_string(id));
    Image im;
    const std::string name = text(j, "file_name", shown_, p);
    im.rgb = image_path(o_, rgb_dir_, name, {shown_});
    im.file_name = name;
    const std::string depth = j.value("depth_file", fs::path(name).replace_extension(".png").string());
    im.depth = image_path(o_, depth_dir_, depth, {shown_});
    im.width = int_member(j, "width", shown_, p);
    im.height = int_member(j, "height", shown_, p);
    if (im.width <= 0 || im.height <= 0) fail({shown_}, p + ": width and height must be > 0");
    // Nothing downstream may allocate by a size no image can have (--no-check-images trusts it).
    check_stated_size(im.width, im.height, {shown_ + ": " + p});
    const std::string stem = fs::path(name).stem().string();
    im.group = j.contains("sequence") ? text(j, "sequence", shown_, p) : group_of_stem(stem);
    if (auto it = j.find("tags"); it != j.end() && it->is_array())
      for (const auto& t : *it)
        if (t.is_string()) im.tags.push_back(t.get<std::string>());
    if (auto l = lists_.find(stem); l != lists_.end())
      for (const auto& t : l->second)
        if (!im.has_tag(t)) im.tags.push_back(t);
    index_of_[id] = images_.size();
    images_.push_back(std::move(im));
  }

  void read_annotation(const json& j, const std::string& p, long& image_id) {
    image_id = integer(j, "image_id", shown_, p);
    const long id = integer(j, "id", shown_, p);
    if (id < 1) fail({shown_}, p + ".id: must be >= 1 (pycocotools treats 0 as unmatched)");
    if (!annotation_ids_.insert(id).second) fail({shown_}, p + ".id: duplicate annotation id " + std::to_string(id));
    auto at = index_of_.find(image_id);
    if (at == index_of_.end()) fail({shown_}, p + ".image_id: no image with id " + std::to_string(image_id));
    Annotation b;
    b.id = id <= std::numeric_limits<int>::max() ? static_cast<int>(id) : 0;  // 0: the next free id
    b.category_id = int_member(j, "category_id", shown_, p);
    if (!r_.dataset.category(b.category_id))
      fail({shown_}, p + ".category_id: no category with id " + std::to_string(b.category_id));
    const json& box = j.contains("bbox") ? j["bbox"] : json();
    if (!box.is_array() || box.size() != 4 ||
        !std::all_of(box.begin(), box.end(), [](const json& v) { return v.is_number(); }))
      fail({shown_}, p + ".bbox: must be 4 numbers [x, y, w, h]");
    b.x = box[0].get<double>(), b.y = box[1].get<double>(), b.w = box[2].get<double>(), b.h = box[3].get<double>();
    b.iscrowd = crowd_flag(j, shown_, p);
    // COCO's area (pycocotools' area ranges read it, not w*h) is kept when it is a number.
    if (auto ar = j.find("area");
        ar != j.end() && ar->is_number() && std::isfinite(ar->get<double>()) && ar->get<double>() >= 0)
      b.area = ar->get<double>();
    if (auto d = j.find("depth_m"); d != j.end() && d->is_number() && d->get<double>() > 0)
      b.depth_m = d->get<double>();
    b.source_file = shown_;
    import_detail::place_box(b, images_[at->second], o_, Where(shown_ + ": " + p), r_.report);
    boxes_[image_id].push_back(b);
  }

  void check_files(const Image& im) const {
    const import_detail::Size size = import_detail::check_rgb(o_, im.rgb, {shown_});
    import_detail::check_depth(o_, im.depth, {shown_});
    if (size.width && (size.width != im.width || size.height != im.height))
      fail({shown_}, "image " + im.rgb + " is " + std::to_string(size.width) + "x" + std::to_string(size.height) +
                         ", the file says " + std::to_string(im.width) + "x" + std::to_string(im.height));
  }

  const ImportOptions& o_;
  ImportResult& r_;
  std::string shown_;
  fs::path rgb_dir_, depth_dir_;
  std::map<std::string, std::vector<std::string>> lists_;
  std::vector<Image> images_;
  std::map<long, std::size_t> index_of_;  // COCO image id → position in images_
  std::map<long, std::vector<Annotation>> boxes_;
  std::map<long, std::string> broken_;  // COCO image id → first error
  std::set<long> annotation_ids_;
};

}  // namespace

ImportResult import_coco(const ImportOptions& o) {
  ImportResult r = import_detail::empty_result("coco", o);
  CocoReader reader(o, r);
  import_detail::for_each_file({annotation_file(o)}, o, r.report, [&](const fs::path& path, const std::string&) {
    // COCO 2017's train annotations are 448 MB; parsed, a file costs
    // several times its size in memory.
    reader.read(read_json(path, std::uint64_t{512} << 20, "a COCO annotation file"));
  });
  reader.assemble();
  import_detail::finish(r);
  return r;
}

}  // namespace timclr::annotations
