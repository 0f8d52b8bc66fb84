#pragma once
// `pairs build --overwrite` on an existing cache builds the replacement in a staging folder
// inside it (<out>/.overwrite) and swaps it in only once complete, so the old cache stays
// usable whatever happens to the new build (a full disk, a kill). The swap itself is idempotent:
// interrupted, it is finished by the next build of that folder. The caller holds the folder's
// DirectoryLock throughout. Cost: the disk holds both caches until the swap.
#include <filesystem>

namespace timclr::pipeline {

inline constexpr const char* kStagingName = ".overwrite";

// <out>/.overwrite
std::filesystem::path staging_dir(const std::filesystem::path& out);

// Finishes a swap that an earlier run started (the staging manifest is complete); leaves an
// incomplete staging folder alone. Returns true when it swapped.
bool finish_pending_swap(const std::filesystem::path& out);

// Replaces the cache in `out` by the complete cache in staging_dir(out): old manifest removed
// first, new shards renamed over the old ones, shards the new cache does not list removed, new
// manifest renamed into place last, staging folder removed. DataError when the staging cache is
// not complete.
void swap_in_staged_cache(const std::filesystem::path& out);

}  // namespace timclr::pipeline
