#pragma once
// The writer stage of the pair-cache pipeline: receives each sample's pairs in plan order, fills
// shard k with the pairs of plan range [k * S, (k + 1) * S), and after each completed shard
// renames it, records its digest and rewrites the manifest (the resume point).
#include <cstdint>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "libdata/core/progress_sink.hpp"
#include "libdata/pairs/pair_plan.hpp"
#include "libdata/pipeline/pair_cache_builder.hpp"
#include "libdata/shards/manifest.hpp"
#include "libdata/shards/pair_record.hpp"
#include "libdata/shards/shard_writer.hpp"

namespace timclr::pipeline {

// One sample's outcome: its pairs, or why it failed.
struct SampleResult {
  pairs::SampleRun run;
  std::vector<shards::EncodedPair> pairs;  // one per plan pair of the run, in order, compressed
  std::string error;                       // non-empty: the sample is defective
};

// "shard-00003.h5", or "worker-1-of-3-shard-00003.h5" so that workers' files never collide.
std::string shard_file_name(std::int64_t shard, int worker, int workers);

class ShardSink {
 public:
  // `manifest` holds the kept shards (the first `kept_shards` of the slice) and defects; pairs in
  // those shards (slice-local index < kept_shards * S) are dropped when they arrive again, and
  // writing starts at shard `kept_shards`.
  ShardSink(const PairCacheOptions& options, const pairs::PairPlan& slice, shards::Manifest& manifest,
            std::size_t kept_shards, ProgressReport& progress);
  ~ShardSink();
  void take(const SampleResult& result);
  // Closes every remaining shard (empty ones too) up to the end of the slice.
  void finish();
  std::int64_t written_shards() const { return written_shards_; }

 private:
  void close_shards_before(std::size_t cursor);
  void open_shard();
  void close_shard();
  std::size_t shard_end(std::size_t shard) const;

  const PairCacheOptions& options_;
  const pairs::PairPlan& slice_;
  shards::Manifest& manifest_;
  std::size_t resume_, current_;
  ProgressReport& progress_;
  std::unique_ptr<shards::ShardWriter> writer_;
  std::set<std::string> defective_;
  std::int64_t written_shards_ = 0, pairs_written_ = 0;
};

}  // namespace timclr::pipeline
