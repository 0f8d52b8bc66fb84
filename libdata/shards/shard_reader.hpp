#pragma once
// Random access to the pairs of a pair cache (a directory with manifest.json and its shards).
// Pair i is found through the manifest's shard list; all shards stay open for the reader's life.
// Thread-safe: only the chunk I/O runs under h5::lock_library(); inflating and un-shuffling
// run on the calling threads, so several readers scale with cores.
#include <cstddef>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "libdata/shards/manifest.hpp"
#include "libdata/shards/pair_record.hpp"

namespace timclr::shards {

class PairShardFile;

class ShardReader : public PairSource {
 public:
  // Opens `cache_dir`. DataError when the manifest is missing or malformed, the build is not
  // complete, a shard is missing or its layout disagrees with the manifest (checksums are not
  // computed here; verify_cache() does that).
  explicit ShardReader(const std::filesystem::path& cache_dir);
  ~ShardReader() override;

  std::size_t size() const override { return offsets_.empty() ? 0 : static_cast<std::size_t>(offsets_.back()); }
  PairRecord read(std::size_t i) const override;
  // Pairs at `indices`, in that order (read shard by shard, row by row, under one lock).
  std::vector<PairRecord> read_batch(const std::vector<std::size_t>& indices) const;
  // Metadata only, without touching the frame datasets.
  const PairMeta& meta(std::size_t i) const;
  const Manifest& manifest() const { return manifest_; }

 private:
  std::pair<std::size_t, std::size_t> locate(std::size_t i) const;  // (shard, row)
  Manifest manifest_;
  std::vector<std::unique_ptr<PairShardFile>> files_;
  std::vector<std::int64_t> offsets_;  // offsets_[k] = pairs before shard k; back() = total
};

struct VerifyReport {
  std::vector<std::string> problems;  // one line each, naming the file
  std::int64_t shards = 0, pairs = 0;
  bool ok() const { return problems.empty(); }
};

// Checks everything a reader trusts: the manifest's schema, completeness and plan coverage,
// each shard's digest, layout, attributes against the build parameters, pair counts, sample
// range and frame offsets. Never throws for a bad cache: every problem goes in the report.
VerifyReport verify_cache(const std::filesystem::path& cache_dir);

// The per-shard part of verify_cache for one manifest entry (present, digest, layout,
// attributes, pair count, sample range): empty when the shard verifies. A resumed build keeps
// a shard only when this is empty.
std::vector<std::string> verify_shard(const std::filesystem::path& cache_dir, const Manifest& manifest,
                                      const ShardEntry& entry);

}  // namespace timclr::shards
