#include "libdata/shards/manifest.hpp"

#include <cstdint>
#include <limits>
#include <type_traits>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/json_fields.hpp"
#include "libdata/shards/shard_file.hpp"

namespace timclr::shards {
namespace {

using nlohmann::json;

// Reads j[key] as T, with a DataError naming the manifest and the key on a missing or mistyped
// value (nlohmann's own messages do not say which file).
// An integer field is range-checked before any conversion (integer_in): a number past 64 bits,
// which nlohmann keeps as a double, converted to an integer was undefined behaviour (fuzzing
// finding 16, "delta_t": 2.04e19).
template <typename T>
T field(const json& j, const char* key, const std::string& source) {
  if (!j.is_object() || !j.contains(key)) fail({source}, std::string("manifest: missing key '") + key + "'");
  const json& v = j.at(key);
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
    if constexpr (std::is_unsigned_v<T>) {
      if (v.is_number_unsigned() && v.get<std::uint64_t>() <= std::numeric_limits<T>::max())
        return static_cast<T>(v.get<std::uint64_t>());
    } else if (const auto n = integer_in(v, std::numeric_limits<T>::min(), std::numeric_limits<T>::max())) {
      return static_cast<T>(*n);
    }
    fail({source}, std::string("manifest: key '") + key + "': " + v.dump() + " is not a whole number in range");
  } else {
    try {
      return v.get<T>();
    } catch (const json::exception&) {
      fail({source}, std::string("manifest: key '") + key + "' has the wrong type");
    }
  }
}

const json& array_field(const json& j, const char* key, const std::string& source) {
  if (!j.is_object() || !j.contains(key) || !j.at(key).is_array())
    fail({source}, std::string("manifest: '") + key + "' must be an array");
  return j.at(key);
}

// Each stored field with its manifest key, in one list that writing and reading both walk, so a
// field cannot be written and not read back. `f(key, member)`.
template <typename Entry, typename F>
void shard_fields(Entry& s, F&& f) {
  f("file", s.file);
  f("pairs", s.pairs);
  f("first_plan_pair", s.first_plan_pair);
  f("plan_pairs", s.plan_pairs);
  f("xxh128", s.digest);
  f("first_sample", s.first_sample);
  f("last_sample", s.last_sample);
}

// The build parameters but the pair mode, which is stored by its name.
template <typename Parameters, typename F>
void parameter_fields(Parameters& p, F&& f) {
  f("delta_t", p.plan.delta_t);
  f("pairs_per_video", p.plan.pairs_per_video);
  f("total_pairs", p.plan.total_pairs);
  f("seed", p.plan.seed);
  f("height", p.height);
  f("width", p.width);
  f("shard_pairs", p.shard_pairs);
  f("deflate_level", p.deflate_level);
  f("views", p.views);
  f("filter", p.filter);
  f("registration", p.registration);
  f("worker", p.worker);
  f("workers", p.workers);
}

// A visitor that stores each field in `j`, and one that reads each from `j` (field's errors).
struct Writer {
  json& j;
  template <typename T>
  void operator()(const char* key, const T& value) const {
    j[key] = value;
  }
};
struct Reader {
  const json& j;
  const std::string& source;
  template <typename T>
  void operator()(const char* key, T& value) const {
    value = field<T>(j, key, source);
  }
};

json shard_to_json(const ShardEntry& s) {
  json j = json::object();
  shard_fields(s, Writer{j});
  return j;
}

ShardEntry shard_from_json(const json& j, const std::string& source) {
  ShardEntry s;
  shard_fields(s, Reader{j, source});
  if (!stays_inside_root(s.file)) fail({source}, "manifest: shard file '" + s.file + "' leaves the cache directory");
  if (s.pairs < 0 || s.pairs > s.plan_pairs) fail({source}, "manifest: shard '" + s.file + "' has a bad pair count");
  return s;
}

}  // namespace

json BuildParameters::to_json() const {
  json j = {{"mode", pairs::to_string(plan.mode)}};
  parameter_fields(*this, Writer{j});
  return j;
}

BuildParameters BuildParameters::from_json(const json& j) {
  const std::string source = "manifest parameters";
  BuildParameters p;
  parameter_fields(p, Reader{j, source});
  try {
    p.plan.mode = pairs::parse_pair_mode(field<std::string>(j, "mode", source));
  } catch (const DataError& e) {
    fail({source}, e.what());
  }
  return p;
}

void validate(const BuildParameters& p) {
  pairs::validate(p.plan);
  if (p.height <= 0 || p.width <= 0 || p.height % 2 || p.width % 2)
    fail("the frame size must be positive and even (got " + std::to_string(p.width) + "x" + std::to_string(p.height) +
         ")");
  if (p.shard_pairs < 1 || static_cast<std::uint64_t>(p.shard_pairs) > kMaxShardPairs)
    fail("shard_pairs must be in 1.." + std::to_string(kMaxShardPairs) + " (got " + std::to_string(p.shard_pairs) +
         ")");
  if (p.deflate_level < 0 || p.deflate_level > 9)
    fail("deflate_level must be in 0..9 (got " + std::to_string(p.deflate_level) + ")");
  if (p.views < 0) fail("views must be >= 0 (got " + std::to_string(p.views) + ")");
}

std::string differing_parameter(const BuildParameters& a, const BuildParameters& b, bool ignore_worker) {
  const json ja = a.to_json(), jb = b.to_json();
  for (auto it = ja.begin(); it != ja.end(); ++it) {
    if (ignore_worker && (it.key() == "worker" || it.key() == "workers")) continue;
    if (jb.at(it.key()) != it.value()) return it.key();
  }
  return {};
}

std::int64_t Manifest::pairs() const {
  std::int64_t n = 0;
  for (const auto& s : shards) n += s.pairs;
  return n;
}

json Manifest::to_json() const {
  json shard_list = json::array(), defect_list = json::array();
  for (const auto& s : shards) shard_list.push_back(shard_to_json(s));
  for (const auto& d : defects)
    defect_list.push_back(
        {{"sample", d.sample}, {"stage", d.stage}, {"reason", d.reason}, {"pairs_lost", d.pairs_lost}});
  json j = {{"format", "timclr-pair-cache"},
            {"format_version", kManifestFormatVersion},
            {"parameters", parameters.to_json()},
            {"plan", {{"digest", plan.digest}, {"total", plan.total}, {"begin", plan.begin}, {"end", plan.end}}},
            {"complete", complete},
            {"pairs", pairs()},
            {"shards", shard_list},
            {"defects", defect_list},
            {"notes", notes}};
  if (!merged_from.empty()) j["merged_from"] = merged_from;
  return j;
}

Manifest Manifest::from_json(const json& j, const std::string& source) {
  if (tag_is(j, "kind", "detection-shards"))
    fail({source},
         "a detection-shard folder (written by `timclr labels shards`), not a pair cache: pretraining "
         "reads a `timclr pairs build` cache; detection shards are for `timclr finetune --data` and "
         "`timclr eval --data`");
  if (field<std::string>(j, "format", source) != "timclr-pair-cache")
    fail({source}, "not a pair-cache manifest ('format' is not \"timclr-pair-cache\")");
  const auto version = field<std::int64_t>(j, "format_version", source);
  if (version != kManifestFormatVersion)
    fail({source}, "manifest format_version " + std::to_string(version) + " is not supported (expected " +
                       std::to_string(kManifestFormatVersion) + ")");
  Manifest m;
  try {
    m.parameters = BuildParameters::from_json(field<json>(j, "parameters", source));
  } catch (const DataError& e) {
    fail({source}, e.what());
  }
  const json plan = field<json>(j, "plan", source);
  m.plan = {field<std::string>(plan, "digest", source), field<std::int64_t>(plan, "total", source),
            field<std::int64_t>(plan, "begin", source), field<std::int64_t>(plan, "end", source)};
  m.complete = field<bool>(j, "complete", source);
  for (const auto& s : array_field(j, "shards", source)) m.shards.push_back(shard_from_json(s, source));
  for (const auto& d : array_field(j, "defects", source))
    m.defects.push_back({field<std::string>(d, "sample", source), field<std::string>(d, "stage", source),
                         field<std::string>(d, "reason", source), field<std::int64_t>(d, "pairs_lost", source)});
  m.notes = field<std::vector<std::string>>(j, "notes", source);
  if (j.contains("merged_from")) m.merged_from = field<std::vector<std::string>>(j, "merged_from", source);
  if (field<std::int64_t>(j, "pairs", source) != m.pairs())
    fail({source}, "manifest: 'pairs' is not the sum of the shards' pair counts");
  return m;
}

void Manifest::save(const std::filesystem::path& dir) const { write_json_atomic(dir / kManifestName, to_json()); }

Manifest Manifest::load(const std::filesystem::path& dir) {
  const auto path = dir / kManifestName;
  return from_json(read_json(path), path.string());
}

}  // namespace timclr::shards
