#include "libdata/pipeline/cache_swap.hpp"

#include <set>
#include <string>

#include "libdata/core/error.hpp"
#include "libdata/core/write_env.hpp"
#include "libdata/shards/manifest.hpp"

namespace timclr::pipeline {

namespace fs = std::filesystem;

fs::path staging_dir(const fs::path& out) { return out / kStagingName; }

bool finish_pending_swap(const fs::path& out) {
  const fs::path staged = staging_dir(out) / shards::kManifestName;
  if (!fs::exists(staged)) return false;
  try {
    if (!shards::Manifest::load(staging_dir(out)).complete) return false;
  } catch (const DataError&) {
    return false;  // torn or foreign: not a finished replacement
  }
  swap_in_staged_cache(out);
  return true;
}

void swap_in_staged_cache(const fs::path& out) {
  const fs::path staging = staging_dir(out);
  const shards::Manifest m = shards::Manifest::load(staging);
  if (!m.complete) fail({(staging / shards::kManifestName).string()}, "the replacement cache is not complete");
  fs::remove(out / shards::kManifestName);
  std::set<std::string> listed;
  for (const auto& s : m.shards) {
    listed.insert(s.file);
    if (fs::exists(staging / s.file) && write_env().rename(staging / s.file, out / s.file) != 0)
      fail({(out / s.file).string()}, "cannot move the new shard into place");
  }
  for (const auto& e : fs::directory_iterator(out)) {
    const std::string name = e.path().filename().string();
    const bool partial = name.find(".partial-") != std::string::npos;
    if (partial || (e.path().extension() == ".h5" && !listed.count(name))) fs::remove(e.path());
  }
  if (write_env().rename(staging / shards::kManifestName, out / shards::kManifestName) != 0)
    fail({(out / shards::kManifestName).string()}, "cannot move the new manifest into place");
  fs::remove_all(staging);
}

}  // namespace timclr::pipeline
