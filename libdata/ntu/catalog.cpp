#include "libdata/ntu/catalog.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdio>

#include "libdata/core/error.hpp"
#include "libdata/core/json_fields.hpp"

namespace timclr::ntu {

bool CatalogEntry::has_defect(const std::string& code) const {
  return std::find(defects.begin(), defects.end(), code) != defects.end();
}

std::string CatalogEntry::depth_frame_path(long index) const {
  char name[64];
  std::snprintf(name, sizeof name, depth_pattern.c_str(), static_cast<int>(index + 1));
  return depth_dir + "/" + name;
}

const CatalogEntry* Catalog::find(const std::string& sample_id) const {
  const auto it = std::lower_bound(samples.begin(), samples.end(), sample_id,
                                   [](const CatalogEntry& e, const std::string& id) { return e.id.str() < id; });
  return it != samples.end() && it->id.str() == sample_id ? &*it : nullptr;
}

std::filesystem::path Catalog::resolve(const std::string& relative) const {
  return std::filesystem::path(root) / relative;
}

nlohmann::json Catalog::to_json() const {
  nlohmann::json j = {{"format", "timclr-ntu-catalog"}, {"version", 1}, {"root", root}, {"count_by", count_by}};
  j["samples"] = nlohmann::json::array();
  for (const auto& e : samples) {
    nlohmann::json s = {{"id", e.id.str()},
                        {"rgb", e.rgb},
                        {"depth_dir", e.depth_dir},
                        {"depth_pattern", e.depth_pattern},
                        {"skeleton", e.skeleton},
                        {"rgb_frames", e.rgb_frames},
                        {"depth_frames", e.depth_frames},
                        {"skeleton_frames", e.skeleton_frames},
                        {"usable_frames", e.usable_frames},
                        {"defects", e.defects}};
    if (!e.skeleton_error.empty()) s["skeleton_error"] = e.skeleton_error;
    if (!e.depth_error.empty()) s["depth_error"] = e.depth_error;
    for (const auto& st : e.stamps)
      s["stamps"].push_back({{"path", st.path}, {"size", st.size}, {"mtime_ns", st.mtime_ns}});
    j["samples"].push_back(std::move(s));
  }
  return j;
}

Catalog Catalog::from_json(const nlohmann::json& j) {
  if (tag_is(j, "format", "timclr-sequences"))
    fail(
        "catalog: this is a sequence catalog (`timclr sequences index`), not an NTU catalog: give it to "
        "`pairs build --sequences`");
  if (!tag_is(j, "format", "timclr-ntu-catalog"))
    fail(
        "catalog: 'format' is not \"timclr-ntu-catalog\" (an `ntu index` output; a `sequences index` output goes "
        "to --sequences)");
  Catalog c;
  std::size_t i = 0;
  // A whole number that fits int64 (converting a number past it would be undefined behaviour:
  // a fuzzing finding).
  const auto whole = [&](const nlohmann::json& o, const char* key, std::int64_t fallback, bool required) {
    if (!o.contains(key)) {
      if (required) fail("catalog: samples[" + std::to_string(i) + "]: no '" + key + "'");
      return fallback;
    }
    const auto& v = o.at(key);
    const auto n = integer_in(v);
    if (!n)
      fail("catalog: samples[" + std::to_string(i) + "]." + key + ": " + v.dump() +
           (v.is_number_integer() ? " is out of range" : " is not a whole number"));
    return *n;
  };
  try {
    c.root = j.at("root").get<std::string>();
    c.count_by = j.value("count_by", "packets");
    for (const auto& s : j.at("samples")) {
      CatalogEntry e;
      const auto id = SampleId::parse(s.at("id").get<std::string>());
      if (!id) fail("catalog: samples[" + std::to_string(i) + "].id is not an NTU sample id");
      e.id = *id;
      e.rgb = s.value("rgb", "");
      e.depth_dir = s.value("depth_dir", "");
      e.depth_pattern = s.value("depth_pattern", "MDepth-%08d.png");
      e.skeleton = s.value("skeleton", "");
      e.rgb_frames = whole(s, "rgb_frames", -1, false);
      e.depth_frames = whole(s, "depth_frames", -1, false);
      e.skeleton_frames = whole(s, "skeleton_frames", -1, false);
      e.usable_frames = whole(s, "usable_frames", 0, false);
      e.defects = s.value("defects", std::vector<std::string>{});
      e.skeleton_error = s.value("skeleton_error", "");
      e.depth_error = s.value("depth_error", "");
      if (s.contains("stamps"))
        for (const auto& st : s["stamps"])
          e.stamps.push_back(
              {st.at("path").get<std::string>(), whole(st, "size", 0, true), whole(st, "mtime_ns", 0, true)});
      c.samples.push_back(std::move(e));
      ++i;
    }
  } catch (const nlohmann::json::exception& e) {
    fail("catalog: samples[" + std::to_string(i) + "]: " + e.what());
  }
  std::sort(c.samples.begin(), c.samples.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  return c;
}

}  // namespace timclr::ntu
