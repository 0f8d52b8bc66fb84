#pragma once
// Builds a pair cache: pair plan → decode each video once → pairs → HDF5 shards + manifest.
// A TBB parallel_pipeline decodes several videos at once (bounded tokens: memory does not grow
// with the dataset) and hands finished pairs, in plan order, to one serial writer stage. Shard k
// always covers plan pairs [k * shard_pairs, (k + 1) * shard_pairs) of this worker's slice, so a
// resumed build, a one-thread build and a many-thread build write byte-identical shards.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "libdata/core/progress_sink.hpp"
#include "libdata/ntu/catalog.hpp"
#include "libdata/pairs/pair_plan.hpp"
#include "libdata/rgbd/rgbd_frames.hpp"
#include "libdata/shards/manifest.hpp"

namespace timclr::pipeline {

// Decodes exactly `frames` (ascending, unique) of one sample at `size`. Throws DataError (naming
// sample and frame) on a defective sample; the builder records that and goes on. Any other
// exception is a bug: it stops the build. This is also the
// seam through which tests inject samples and faults without videos.
using FrameLoader = std::function<std::vector<rgbd::RgbdFrame>(const ntu::CatalogEntry& entry,
                                                               const std::vector<long>& frames, cv::Size size)>;

// The build parameters (plan, frame size, shard_pairs, deflate level, views, filter,
// registration, worker of workers: recorded in the manifest, see shards::BuildParameters) plus
// what only this run needs.
struct PairCacheOptions : shards::BuildParameters {
  std::filesystem::path out;
  int threads = 0;  // 0 = all cores
  std::vector<std::string> notes;
  bool overwrite = false;
  ProgressSink* progress = nullptr;  // null: silent (the CLI hands the terminal line)
  // Test hook: called in the writer stage after each pair is appended, with the pairs written
  // by this run so far (the CLI's --kill-after-pairs raises SIGKILL from here).
  std::function<void(std::int64_t)> after_pair;
};

struct PairCacheReport {
  std::int64_t planned = 0;      // pairs in this worker's slice
  std::int64_t pairs = 0;        // pairs in the cache now
  std::int64_t kept_shards = 0;  // complete shards kept from an earlier run
  std::int64_t written_shards = 0;
  std::int64_t defects = 0;  // samples skipped (plan) or failed (load)
  double seconds = 0;
};

// Plans `entries` (already filtered) and writes or resumes the cache in options.out.
// Refuses (DataError naming the differing parameter) to touch a cache built with other
// parameters unless options.overwrite. A sample whose load throws DataError is recorded in the
// manifest's defect report and skipped; any other exception stops the build (and propagates).
// DataError naming the parameter (by its manifest name) when one is out of range.
PairCacheReport build_pair_cache(const std::vector<ntu::CatalogEntry>& entries, const PairCacheOptions& options,
                                 const FrameLoader& load);

}  // namespace timclr::pipeline
