#include "libdata/sequences/sequence_catalog.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/json_fields.hpp"

namespace timclr::sequences {

using nlohmann::json;

// ---- registration -----------------------------------------------------------------------

json Registration::to_json() const {
  json j = {{"kind", kind}, {"from", from}};
  if (kind == "affine")
    j["depth_to_rgb"] = {{affine(0, 0), affine(0, 1), affine(0, 2)}, {affine(1, 0), affine(1, 1), affine(1, 2)}};
  return j;
}

cv::Matx23d affine_from_json(const json& m, const std::string& file, const std::string& key) {
  if (!m.is_array() || m.size() != 2) fail({file}, key + ": must be [[a, b, c], [d, e, f]] (depth px -> RGB px)");
  cv::Matx23d a;
  for (int r = 0; r < 2; ++r) {
    if (!m[r].is_array() || m[r].size() != 3) fail({file}, key + ": must be [[a, b, c], [d, e, f]]");
    for (int c = 0; c < 3; ++c) {
      if (!m[r][c].is_number() || !std::isfinite(m[r][c].get<double>()))
        fail({file}, key + "[" + std::to_string(r) + "][" + std::to_string(c) + "]: must be a finite number");
      a(r, c) = m[r][c].get<double>();
    }
  }
  if (std::abs(a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0)) < 1e-9) fail({file}, key + ": the map is singular");
  return a;
}

Registration Registration::from_json(const json& j, const std::string& file) {
  Registration r;
  if (!j.is_object() || !j.contains("kind") || !j["kind"].is_string()) fail({file}, "$.registration.kind: missing");
  r.kind = j["kind"].get<std::string>();
  if (r.kind != "registered" && r.kind != "affine")
    fail({file}, "$.registration.kind: '" + r.kind + "' (expected registered or affine)");
  r.from = j.value("from", std::string());
  if (r.kind == "affine")
    r.affine = affine_from_json(j.value("depth_to_rgb", json()), file, "$.registration.depth_to_rgb");
  return r;
}

// ---- the catalog file -------------------------------------------------------------------

json SequenceCatalog::to_json() const {
  json j = {{"format", "timclr-sequences"},
            {"version", 1},
            {"root", root},
            {"layout", layout},
            {"depth_scale_mm", depth_scale_mm},
            {"registration", registration.to_json()},
            {"sequences", json::array()},
            {"skipped", json::array()}};
  for (const auto& s : sequences) {
    json e = {{"name", s.name},
              {"frames", s.frames},
              {"rgb_size", {s.rgb_size.width, s.rgb_size.height}},
              {"depth_size", {s.depth_size.width, s.depth_size.height}},
              {"depth_frames", s.depth_frames},
              {"notes", s.notes}};
    if (!s.rgb_video.empty()) e["rgb_video"] = s.rgb_video;
    if (!s.rgb_frames.empty()) e["rgb_frames"] = s.rgb_frames;
    if (!s.times.empty()) e["times"] = s.times;
    j["sequences"].push_back(std::move(e));
  }
  for (const auto& k : skipped) j["skipped"].push_back({{"path", k.path}, {"reason", k.reason}});
  return j;
}

namespace {

// v as an integer in [lo, hi] (`path` names it).
long integer_value(const json& v, const std::string& path, const std::string& file, long lo, long hi) {
  const auto n = integer_in(v, lo, hi);
  if (!n) fail({file}, path + ": must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return static_cast<long>(*n);
}

cv::Size size_value(const json& e, const std::string& key, const std::string& where, const std::string& file) {
  const json& pair = e.at(key);
  if (!pair.is_array() || pair.size() != 2) fail({file}, where + "." + key + ": must be [width, height]");
  constexpr long kMaxSide = 1 << 20;
  return {static_cast<int>(integer_value(pair[0], where + "." + key + "[0]", file, 1, kMaxSide)),
          static_cast<int>(integer_value(pair[1], where + "." + key + "[1]", file, 1, kMaxSide))};
}

}  // namespace

SequenceCatalog SequenceCatalog::from_json(const json& j, const std::string& file) {
  if (!tag_is(j, "format", "timclr-sequences"))
    fail({file}, "not a sequence catalog (no \"format\": \"timclr-sequences\"; a `timclr sequences index` output)");
  SequenceCatalog c;
  try {
    c.root = j.at("root").get<std::string>();
    c.layout = j.at("layout").get<std::string>();
    c.depth_scale_mm = j.at("depth_scale_mm").get<double>();
    if (!(c.depth_scale_mm > 0) || !std::isfinite(c.depth_scale_mm))
      fail({file}, "$.depth_scale_mm: must be a positive number");
    c.registration = Registration::from_json(j.at("registration"), file);
    for (const auto& e : j.at("sequences")) {
      Sequence s;
      s.name = e.at("name").get<std::string>();
      const std::string where = "$.sequences['" + s.name + "']";
      s.frames = integer_value(e.at("frames"), where + ".frames", file, 1, std::numeric_limits<int>::max());
      s.rgb_size = size_value(e, "rgb_size", where, file);
      s.depth_size = size_value(e, "depth_size", where, file);
      s.depth_frames = e.at("depth_frames").get<std::vector<std::string>>();
      s.rgb_video = e.value("rgb_video", std::string());
      if (e.contains("rgb_frames")) s.rgb_frames = e["rgb_frames"].get<std::vector<std::string>>();
      if (e.contains("times")) s.times = e["times"].get<std::vector<double>>();
      s.notes = e.value("notes", std::vector<std::string>{});
      const auto rgb_count = s.rgb_video.empty() ? static_cast<long>(s.rgb_frames.size()) : s.frames;
      if (s.name.empty() || s.frames < 1 || static_cast<long>(s.depth_frames.size()) < s.frames ||
          rgb_count < s.frames || s.rgb_size.width < 1 || s.rgb_size.height < 1)
        fail({file}, "$.sequences['" + s.name + "']: inconsistent (frames, file lists or sizes)");
      c.sequences.push_back(std::move(s));
    }
    for (const auto& k : j.value("skipped", json::array()))
      c.skipped.push_back({k.value("path", std::string()), k.value("reason", std::string())});
  } catch (const json::exception& e) {
    fail({file}, std::string("malformed sequence catalog: ") + e.what());
  }
  return c;
}

fs::path SequenceCatalog::resolve(const std::string& relative) const { return fs::path(root) / relative; }

std::string sample_key(const std::string& name) {
  if (name.size() <= 20) return name;
  return name.substr(0, 11) + "~" + bytes_digest(name).substr(0, 8);
}

const Sequence* SequenceCatalog::find(const std::string& name) const {
  for (const auto& s : sequences)
    if (s.name == name || sample_key(s.name) == name) return &s;
  return nullptr;
}

std::string SequenceCatalog::digest() const {
  return bytes_digest(json{{"depth_scale_mm", depth_scale_mm}, {"registration", registration.to_json()}}.dump());
}

double median_frame_rate(const SequenceCatalog& catalog) {
  std::vector<double> rates;
  for (const auto& s : catalog.sequences)
    if (s.times.size() >= 2 && s.times.back() > s.times.front())
      rates.push_back(static_cast<double>(s.times.size() - 1) / (s.times.back() - s.times.front()));
  if (rates.empty()) return 0;
  std::sort(rates.begin(), rates.end());
  const auto n = rates.size();
  return n % 2 ? rates[n / 2] : 0.5 * (rates[n / 2 - 1] + rates[n / 2]);
}

std::vector<ntu::CatalogEntry> plan_entries(const SequenceCatalog& catalog) {
  std::vector<ntu::CatalogEntry> out;
  for (const auto& s : catalog.sequences) {
    ntu::CatalogEntry e;
    e.id = ntu::SampleId::named(sample_key(s.name));
    e.rgb = s.rgb_video.empty() ? s.rgb_frames.front() : s.rgb_video;
    e.rgb_frames = s.frames;
    e.depth_frames = s.frames;
    e.usable_frames = s.frames;
    out.push_back(std::move(e));
  }
  return out;
}

registration::DepthToColorMap depth_map(const SequenceCatalog& catalog) {
  registration::DepthToColorMap m;
  m.affine = catalog.registration.affine;
  m.source = catalog.registration.from;
  return m;
}

}  // namespace timclr::sequences
