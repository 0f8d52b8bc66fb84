#include "libdata/annotations/formats/factor_sidecar.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <unordered_map>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/json_fields.hpp"

namespace timclr::annotations {

using nlohmann::json;

namespace {

double iou(const Annotation& a, const double* b) {
  const double x0 = std::max(a.x, b[0]), y0 = std::max(a.y, b[1]);
  const double x1 = std::min(a.x + a.w, b[0] + b[2]), y1 = std::min(a.y + a.h, b[1] + b[3]);
  const double inter = std::max(0.0, x1 - x0) * std::max(0.0, y1 - y0);
  const double uni = a.w * a.h + b[2] * b[3] - inter;
  return uni > 0 ? inter / uni : 0;
}

}  // namespace

void write_factor_sidecar(const fs::path& path, const Dataset& d) {
  std::unordered_map<int, json> boxes;
  for (const auto& a : d.annotations) {
    json b = {{"bbox", {a.x, a.y, a.w, a.h}}, {"factors", factors_json(a.factors)}};
    boxes[a.image_id].push_back(std::move(b));
  }
  json images = json::array();
  for (const auto& im : d.images) {
    json j = {{"rgb", im.rgb}, {"factors", factors_json(im.factors)}, {"boxes", json::array()}};
    if (auto it = boxes.find(im.id); it != boxes.end()) j["boxes"] = std::move(it->second);
    images.push_back(std::move(j));
  }
  write_json_atomic(path, {{"format", "timclr-factors"}, {"version", 1}, {"images", std::move(images)}});
}

void attach_factor_sidecar(ImportResult& r) {
  const fs::path path = r.dataset.root / kFactorSidecar;
  if (!fs::exists(path)) return;
  const std::string file = path.string();
  const json doc = read_json(path);
  if (!tag_is(doc, "format", "timclr-factors")) fail({file}, "$.format: must be \"timclr-factors\"");
  if (!doc.contains("images") || !doc["images"].is_array()) fail({file}, "$.images: missing or not an array");
  std::unordered_map<std::string, std::size_t> entry_of;
  const json& entries = doc["images"];
  for (std::size_t k = 0; k < entries.size(); ++k) {
    if (!entries[k].is_object() || !entries[k].contains("rgb") || !entries[k]["rgb"].is_string())
      fail({file}, "images[" + std::to_string(k) + "].rgb: missing or not a string");
    entry_of[entries[k]["rgb"].get<std::string>()] = k;
  }
  std::unordered_map<int, std::vector<Annotation*>> boxes;
  for (auto& a : r.dataset.annotations) boxes[a.image_id].push_back(&a);
  std::size_t images = 0, matched = 0;
  for (auto& im : r.dataset.images) {
    auto it = entry_of.find(im.rgb);
    if (it == entry_of.end()) continue;
    const std::string p = "images[" + std::to_string(it->second) + "]";
    const json& e = entries[it->second];
    if (e.contains("factors")) im.factors = factors_from_json(e["factors"], file, p + ".factors");
    ++images;
    const json empty = json::array();
    const json& listed = e.contains("boxes") ? e["boxes"] : empty;
    for (Annotation* a : boxes[im.id]) {
      double best = 0;
      std::size_t best_k = 0;
      for (std::size_t k = 0; k < listed.size(); ++k) {
        const json& bb = listed[k].value("bbox", json::array());
        if (!bb.is_array() || bb.size() != 4 || !bb[0].is_number() || !bb[1].is_number() || !bb[2].is_number() ||
            !bb[3].is_number())
          fail({file}, p + ".boxes[" + std::to_string(k) + "].bbox: must hold 4 numbers");
        const double b[4] = {bb[0].get<double>(), bb[1].get<double>(), bb[2].get<double>(), bb[3].get<double>()};
        const double v = iou(*a, b);
        if (v > best) best = v, best_k = k;
      }
      if (best >= 0.9 && listed[best_k].contains("factors")) {
        a->factors =
            factors_from_json(listed[best_k]["factors"], file, p + ".boxes[" + std::to_string(best_k) + "].factors");
        ++matched;
      } else {
        r.report.warnings.push_back(a->source_file + ": a box of " + im.rgb + " has no match in " + kFactorSidecar);
      }
    }
  }
  r.report.notes.push_back(std::string(kFactorSidecar) + ": factors attached to " + std::to_string(images) +
                           " images and " + std::to_string(matched) + " of " +
                           std::to_string(r.dataset.annotations.size()) + " boxes");
}

}  // namespace timclr::annotations
