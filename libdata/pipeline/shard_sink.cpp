#include "libdata/pipeline/shard_sink.hpp"

#include <algorithm>
#include <cstdio>

#include "libdata/core/files.hpp"

namespace timclr::pipeline {

std::string shard_file_name(std::int64_t shard, int worker, int workers) {
  char name[64];
  if (workers > 1)
    std::snprintf(name, sizeof name, "worker-%d-of-%d-shard-%05lld.h5", worker, workers, static_cast<long long>(shard));
  else
    std::snprintf(name, sizeof name, "shard-%05lld.h5", static_cast<long long>(shard));
  return name;
}

ShardSink::ShardSink(const PairCacheOptions& options, const pairs::PairPlan& slice, shards::Manifest& manifest,
                     std::size_t kept_shards, ProgressReport& progress)
    : options_(options),
      slice_(slice),
      manifest_(manifest),
      resume_(std::min(slice.pairs.size(), kept_shards * static_cast<std::size_t>(options.shard_pairs))),
      // Counted in shards, not pairs: when every shard is kept the last one may be short, and
      // resume_ / S would point back at it.
      current_(kept_shards),
      progress_(progress) {
  for (const auto& d : manifest_.defects) defective_.insert(d.sample);
}

ShardSink::~ShardSink() = default;

std::size_t ShardSink::shard_end(std::size_t shard) const {
  return std::min(slice_.pairs.size(), (shard + 1) * static_cast<std::size_t>(options_.shard_pairs));
}

void ShardSink::take(const SampleResult& result) {
  const pairs::SampleRun& run = result.run;
  if (!result.error.empty()) {
    const std::string sample = slice_.pairs[run.begin].sample.str();
    // A defect found before an interruption is already in the manifest.
    if (defective_.insert(sample).second)
      manifest_.defects.push_back({sample, "load", result.error, static_cast<std::int64_t>(run.end - run.begin)});
    progress_.advance(run.end - std::max(run.begin, resume_));
  } else {
    for (std::size_t i = std::max(run.begin, resume_); i < run.end; ++i) {
      close_shards_before(i);
      if (!writer_) open_shard();
      writer_->append(result.pairs[i - run.begin]);
      progress_.advance();
      if (options_.after_pair) options_.after_pair(++pairs_written_);
    }
  }
  close_shards_before(run.end);
}

void ShardSink::finish() { close_shards_before(slice_.pairs.size() + 1); }

void ShardSink::close_shards_before(std::size_t cursor) {
  const std::size_t shards = (slice_.pairs.size() + options_.shard_pairs - 1) / options_.shard_pairs;
  while (current_ < shards && shard_end(current_) <= cursor) close_shard();
}

void ShardSink::open_shard() {
  writer_ = std::make_unique<shards::ShardWriter>(
      options_.out / shard_file_name(static_cast<std::int64_t>(current_), options_.worker, options_.workers), options_,
      static_cast<std::int64_t>(slice_.offset + current_ * options_.shard_pairs));
}

void ShardSink::close_shard() {
  const auto S = static_cast<std::size_t>(options_.shard_pairs);
  const std::string file = shard_file_name(static_cast<std::int64_t>(current_), options_.worker, options_.workers);
  if (!writer_) open_shard();  // every sample of this shard failed: an empty shard keeps the tiling
  const auto pairs = static_cast<std::int64_t>(writer_->pairs());
  writer_->finish();
  writer_.reset();
  const std::size_t begin = current_ * S, end = shard_end(current_);
  manifest_.shards.push_back({file, pairs, static_cast<std::int64_t>(slice_.offset + begin),
                              static_cast<std::int64_t>(end - begin), file_digest(options_.out / file),
                              slice_.pairs[begin].sample.str(), slice_.pairs[end - 1].sample.str()});
  manifest_.save(options_.out);
  ++written_shards_;
  ++current_;
}

}  // namespace timclr::pipeline
