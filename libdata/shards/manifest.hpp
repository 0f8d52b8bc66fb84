#pragma once
// manifest.json of a pair cache: the build parameters, the slice of the pair plan this cache
// holds, its shards (file, pair count, XXH3-128 digest, sample range) and the defect report. It is
// what a resumed build, a merge and every reader trust. JSON Schema:
// schemas/pair-cache-manifest.schema.json.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "libdata/pairs/plan_options.hpp"

namespace timclr::shards {

inline constexpr std::int64_t kManifestFormatVersion = 1;
inline constexpr const char* kManifestName = "manifest.json";

// Everything that decides a cache's content, in one struct: the pair plan's options, the shard
// layout and what the samples were filtered and registered with. The builder takes it (its
// options extend it), the manifest records it and every shard carries its plan part as
// attributes; the CLI's defaults are its defaults. Two builds with equal parameters and an equal
// plan digest write the same shards. Thread count is not a parameter: it never changes the content.
struct BuildParameters {
  pairs::PlanOptions plan;               // delta_t, pairs_per_video, total_pairs, mode, seed
  std::int64_t height = 256, width = 0;  // frame size in the shards
  std::int64_t shard_pairs = 1024;
  std::int64_t deflate_level = 1;
  std::int64_t views = 0;
  std::string filter;        // the sample filter, as the user gave it ("" = all)
  std::string registration;  // digest of the registration table, or "defaults"
  std::int64_t worker = 0, workers = 1;

  // JSON keys: the names above, the plan's at top level ("delta_t", "mode": its name, ...).
  nlohmann::json to_json() const;
  static BuildParameters from_json(const nlohmann::json& j);
};

// DataError naming the first value out of range, by its name above: the plan's (pairs::validate),
// a frame size that is not positive and even, shard_pairs outside 1..kMaxShardPairs, a deflate
// level outside 0..9, negative views.
void validate(const BuildParameters& parameters);

// The name of the first parameter that differs ("delta_t", "seed", ...), or "" when all match.
// `ignore_worker` skips worker/workers (merge compares workers of one build).
std::string differing_parameter(const BuildParameters& a, const BuildParameters& b, bool ignore_worker = false);

// The part of the whole (one-machine) plan that a cache holds: plan pairs [begin, end).
struct PlanSlice {
  std::string digest;  // PairPlan::digest() of the whole plan
  std::int64_t total = 0;
  std::int64_t begin = 0, end = 0;
};

struct ShardEntry {
  std::string file;  // relative to the cache directory
  std::int64_t pairs = 0;
  std::int64_t first_plan_pair = 0;  // plan index of the first pair it may hold
  std::int64_t plan_pairs = 0;       // plan pairs it covers (pairs < plan_pairs when samples failed)
  std::string digest;                // XXH3-128 of the file (file_digest)
  std::string first_sample, last_sample;
};

struct Defect {
  std::string sample;
  std::string stage;  // "plan" (skipped before decoding) or "load" (decoding or reading failed)
  std::string reason;
  std::int64_t pairs_lost = 0;
};

struct Manifest {
  BuildParameters parameters;
  PlanSlice plan;
  bool complete = false;
  std::vector<ShardEntry> shards;
  std::vector<Defect> defects;
  std::vector<std::string> notes;        // e.g. that the default registration was used
  std::vector<std::string> merged_from;  // caches joined by `pairs merge`

  std::int64_t pairs() const;  // sum over shards
  nlohmann::json to_json() const;
  // DataError naming `source` and the offending key when the JSON does not match the schema.
  static Manifest from_json(const nlohmann::json& j, const std::string& source);
  // <dir>/manifest.json, written atomically.
  void save(const std::filesystem::path& dir) const;
  static Manifest load(const std::filesystem::path& dir);
};

}  // namespace timclr::shards
