// COCO ground truth and results JSON in, metrics JSON out.
#include "libdata/eval/coco_results.hpp"

#include <cmath>
#include <set>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"

namespace timclr::eval {

namespace {

using nlohmann::json;

// Python's json writes NaN, Infinity and -Infinity, which JSON (and nlohmann) reject: outside
// strings they become null, so that the entry holding one is named by the value checks.
std::string null_non_finite(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      out += c;
      if (c == '\\' && i + 1 < text.size())
        out += text[++i];
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    bool replaced = false;
    for (const char* token : {"NaN", "Infinity", "-Infinity"}) {
      const std::size_t n = std::char_traits<char>::length(token);
      if (text.compare(i, n, token) == 0) {
        out += "null";
        i += n - 1;
        replaced = true;
        break;
      }
    }
    if (!replaced) out += c;
  }
  return out;
}

json parse(const std::filesystem::path& file) {
  const std::string text = null_non_finite(read_file(file, std::uint64_t{1} << 30, "a COCO results file"));
  try {
    return json::parse(text);
  } catch (const json::exception& e) {  // out_of_range ("2e308") as well as parse_error (found by fuzzing)
    fail({file.string()}, std::string("not valid JSON: ") + e.what());
  }
}

struct Entry {
  const json& j;
  std::string where;  // "file: annotations[3]"

  const json& member(const char* key) const {
    if (!j.is_object()) fail(where + ": must be an object");
    auto it = j.find(key);
    if (it == j.end()) fail(where + "." + key + ": missing");
    return *it;
  }
  std::int64_t integer(const char* key) const {
    const json& v = member(key);
    if (v.is_number_integer()) {
      if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(INT64_MAX))
        fail(where + "." + key + ": " + v.dump() + " is out of range");
      return v.get<std::int64_t>();
    }
    if (v.is_number_float() && std::isfinite(v.get<double>()) && std::floor(v.get<double>()) == v.get<double>() &&
        std::fabs(v.get<double>()) < 9e15)
      return static_cast<std::int64_t>(v.get<double>());
    fail(where + "." + key + ": must be an integer, got " + v.dump());
  }
  double number(const char* key) const {
    const json& v = member(key);
    if (!v.is_number())
      fail(where + "." + key + ": must be a finite number, got " + (v.is_null() ? "NaN/Infinity/null" : v.dump()));
    return v.get<double>();
  }
  CocoBox box() const {
    const json& v = member("bbox");
    if (!v.is_array() || v.size() != 4) fail(where + ".bbox: must be [x, y, w, h], got " + v.dump());
    double b[4];
    for (int i = 0; i < 4; ++i) {
      if (!v[i].is_number())
        fail(where + ".bbox[" + std::to_string(i) + "]: must be a finite number, got " +
             (v[i].is_null() ? "NaN/Infinity/null" : v[i].dump()));
      b[i] = v[i].get<double>();
    }
    if (b[2] < 0 || b[3] < 0) fail(where + ".bbox: width and height must be >= 0, got " + v.dump());
    return {b[0], b[1], b[2], b[3]};
  }
};

const json& array_member(const json& doc, const char* key, const std::filesystem::path& file) {
  if (!doc.is_object()) fail({file.string()}, "a COCO ground-truth file must be a JSON object");
  auto it = doc.find(key);
  if (it == doc.end() || !it->is_array()) fail({file.string()}, std::string(key) + ": missing or not an array");
  return *it;
}

std::string index_of(const std::filesystem::path& file, const char* list, std::size_t k) {
  return file.string() + ": " + list + "[" + std::to_string(k) + "]";
}

}  // namespace

CocoGroundTruthSet read_coco_ground_truth(const std::filesystem::path& file) {
  const json doc = parse(file);
  CocoGroundTruthSet gt;
  const json& images = array_member(doc, "images", file);
  for (std::size_t k = 0; k < images.size(); ++k)
    gt.image_ids.push_back(Entry{images[k], index_of(file, "images", k)}.integer("id"));
  const json& cats = array_member(doc, "categories", file);
  for (std::size_t k = 0; k < cats.size(); ++k) {
    const Entry e{cats[k], index_of(file, "categories", k)};
    CocoCategory c;
    c.id = e.integer("id");
    const json& name = e.member("name");
    if (!name.is_string()) fail(e.where + ".name: must be a string");
    c.name = name.get<std::string>();
    gt.categories.push_back(c);
  }
  const json& anns = array_member(doc, "annotations", file);
  for (std::size_t k = 0; k < anns.size(); ++k) {
    const Entry e{anns[k], index_of(file, "annotations", k)};
    CocoGroundTruth a;
    a.id = e.integer("id");
    a.image_id = e.integer("image_id");
    a.category_id = e.integer("category_id");
    a.box = e.box();
    a.area = e.number("area");
    if (e.j.contains("iscrowd")) {
      const json& c = e.j["iscrowd"];
      if (c.is_boolean())
        a.crowd = c.get<bool>();
      else
        a.crowd = e.integer("iscrowd") != 0;
    }
    gt.annotations.push_back(a);
  }
  try {
    CocoEvaluator check(gt);  // ids, references and ranges, named by annotation index
  } catch (const DataError& err) {
    fail({file.string()}, err.what());
  }
  return gt;
}

nlohmann::json coco_results_json(const std::vector<CocoDetection>& detections,
                                 const std::map<std::int64_t, std::string>& file_names,
                                 const std::map<std::int64_t, std::string>& category_names) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& d : detections) {
    nlohmann::json j = {{"image_id", d.image_id},
                        {"category_id", d.category_id},
                        {"bbox", {d.box.x, d.box.y, d.box.w, d.box.h}},
                        {"score", d.score}};
    if (auto it = file_names.find(d.image_id); it != file_names.end()) j["file_name"] = it->second;
    if (auto it = category_names.find(d.category_id); it != category_names.end()) j["category"] = it->second;
    out.push_back(std::move(j));
  }
  return out;
}

void write_coco_results(const std::filesystem::path& file, const std::vector<CocoDetection>& detections,
                        const std::map<std::int64_t, std::string>& file_names,
                        const std::map<std::int64_t, std::string>& category_names) {
  write_json_atomic(file, coco_results_json(detections, file_names, category_names));
}

std::vector<CocoDetection> read_coco_results(const std::filesystem::path& file) {
  const json doc = parse(file);
  if (!doc.is_array())
    fail({file.string()}, "a COCO results file must be a JSON list of {image_id, category_id, bbox, score}");
  std::vector<CocoDetection> out;
  out.reserve(doc.size());
  for (std::size_t k = 0; k < doc.size(); ++k) {
    const Entry e{doc[k], file.string() + ": [" + std::to_string(k) + "]"};
    CocoDetection d;
    d.image_id = e.integer("image_id");
    d.category_id = e.integer("category_id");
    d.box = e.box();
    d.score = e.number("score");
    out.push_back(d);
  }
  return out;
}

CocoGroundTruthSet coco_ground_truth(const annotations::Dataset& dataset, const std::vector<int>& image_ids) {
  const std::set<int> wanted(image_ids.begin(), image_ids.end());
  CocoGroundTruthSet gt;
  for (const auto& image : dataset.images)
    if (wanted.empty() || wanted.count(image.id)) gt.image_ids.push_back(image.id);
  for (const auto& c : dataset.categories) gt.categories.push_back({c.id, c.name});
  for (const auto& a : dataset.annotations) {
    if (!wanted.empty() && !wanted.count(a.image_id)) continue;
    gt.annotations.push_back(
        {a.id, a.image_id, a.category_id, {a.x, a.y, a.w, a.h}, a.area.value_or(a.w * a.h), a.iscrowd != 0});
  }
  return gt;
}

json metrics_json(const CocoMetrics& m) {
  json stats = json::object(), list = json::array(), categories = json::array();
  for (int s = 0; s < kCocoStats; ++s) {
    stats[coco_stat_name(s)] = m.stats[s];
    list.push_back(m.stats[s]);
  }
  for (std::size_t k = 0; k < m.categories.size(); ++k) {
    double recall = 0;
    int n = 0;
    for (int t = 0; t < CocoMetrics::T; ++t) {
      const double r = m.recall_at(t, k, 0, CocoMetrics::M - 1);
      if (r > -1) recall += r, ++n;
    }
    categories.push_back({{"id", m.categories[k].id},
                          {"name", m.categories[k].name},
                          {"AP", m.category_ap(k)},
                          {"AP50", m.category_ap(k, 0)},
                          {"AP75", m.category_ap(k, 5)},
                          {"AR100", n ? recall / n : -1.0}});
  }
  return {{"iou_type", "bbox"},         {"stats", stats},           {"pycocotools_stats", list}, {"images", m.images},
          {"detections", m.detections}, {"categories", categories}, {"summary", coco_summary(m)}};
}

}  // namespace timclr::eval
