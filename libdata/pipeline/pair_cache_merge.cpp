#include "libdata/pipeline/pair_cache_merge.hpp"

#include <algorithm>
#include <set>

#include "libdata/core/directory_lock.hpp"
#include "libdata/core/error.hpp"

namespace timclr::pipeline {
namespace {

namespace fs = std::filesystem;
using shards::Manifest;

struct Input {
  fs::path dir;
  Manifest manifest;
};

void check_compatible(const Input& first, const Input& other) {
  const std::string where = (other.dir / shards::kManifestName).string();
  const std::string diff = shards::differing_parameter(first.manifest.parameters, other.manifest.parameters, true);
  if (!diff.empty())
    fail({where}, "built with " + diff + " = " + other.manifest.parameters.to_json()[diff].dump() + ", but " +
                      first.dir.string() + " with " + first.manifest.parameters.to_json()[diff].dump());
  if (other.manifest.plan.digest != first.manifest.plan.digest)
    fail({where}, "its pair plan differs from that of " + first.dir.string() + " (other catalog or filters)");
  if (other.manifest.parameters.workers != first.manifest.parameters.workers)
    fail({where}, "built as one of " + std::to_string(other.manifest.parameters.workers) + " workers, but " +
                      first.dir.string() + " as one of " + std::to_string(first.manifest.parameters.workers));
}

// Missing, or holding nothing but a writer's lock file.
bool is_empty_output(const fs::path& out) {
  if (!fs::exists(out)) return true;
  for (const auto& e : fs::directory_iterator(out))
    if (!is_lock_file(e.path())) return false;
  return true;
}

void link_or_copy(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::create_hard_link(from, to, ec);
  if (ec) fs::copy_file(from, to);
}

}  // namespace

Manifest merge_pair_caches(const std::vector<fs::path>& dirs, const fs::path& out) {
  if (dirs.empty()) fail("pairs merge: give at least one worker cache");
  std::vector<Input> inputs;
  for (const auto& d : dirs) {
    inputs.push_back({d, Manifest::load(d)});
    if (!inputs.back().manifest.complete)
      fail({(d / shards::kManifestName).string()}, "this worker's build is not complete: re-run it first");
    check_compatible(inputs.front(), inputs.back());
  }
  std::sort(inputs.begin(), inputs.end(),
            [](const Input& a, const Input& b) { return a.manifest.plan.begin < b.manifest.plan.begin; });
  std::int64_t next = 0;
  for (const auto& in : inputs) {
    if (in.manifest.plan.begin != next)
      fail({in.dir.string()}, "its plan slice starts at pair " + std::to_string(in.manifest.plan.begin) +
                                  ", expected " + std::to_string(next) +
                                  " (a worker is missing, or given twice, or the slices overlap)");
    next = in.manifest.plan.end;
  }
  if (next != inputs.front().manifest.plan.total)
    fail("pairs merge: the workers cover plan pairs [0, " + std::to_string(next) + ") of " +
         std::to_string(inputs.front().manifest.plan.total) + ": a worker is missing");
  if (!is_empty_output(out)) fail({out.string()}, "exists and is not empty: choose another --out");
  // One writer per output; checked again under the lock (another merge may have just filled it).
  const DirectoryLock lock(out, "pairs merge");
  if (!is_empty_output(out)) fail({out.string()}, "exists and is not empty: choose another --out");

  Manifest merged;
  merged.parameters = inputs.front().manifest.parameters;
  merged.parameters.worker = -1;
  merged.plan = inputs.front().manifest.plan;
  merged.plan.begin = 0;
  merged.plan.end = merged.plan.total;
  merged.complete = true;
  std::set<std::string> names;
  for (const auto& in : inputs) {
    for (const auto& s : in.manifest.shards) {
      if (!names.insert(s.file).second) fail({in.dir.string()}, "shard file name " + s.file + " occurs twice");
      link_or_copy(in.dir / s.file, out / s.file);
      merged.shards.push_back(s);
    }
    merged.defects.insert(merged.defects.end(), in.manifest.defects.begin(), in.manifest.defects.end());
    for (const auto& n : in.manifest.notes)
      if (std::find(merged.notes.begin(), merged.notes.end(), n) == merged.notes.end()) merged.notes.push_back(n);
    merged.merged_from.push_back(fs::absolute(in.dir).lexically_normal().string());
  }
  merged.save(out);
  return merged;
}

}  // namespace timclr::pipeline
