#pragma once
// Writes one HDF5 pair shard (layout: schemas/pair-shards.md). Pairs are appended one by one;
// the file lives under partial_path(target) until finish() renames it into place, so a crash
// never leaves a file that looks complete. Equal pairs appended in the same order give
// byte-identical files (no timestamps), which is what lets a resumed build match a clean one.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "libdata/shards/manifest.hpp"
#include "libdata/shards/pair_chunks.hpp"
#include "libdata/shards/pair_record.hpp"

namespace timclr::shards {

inline constexpr std::int64_t kPairShardFormatVersion = 1;
// zlib level for rgb/depth, chosen by measurement (see schemas/pair-shards.md, "Compression").
inline constexpr int kDefaultDeflateLevel = 1;
// Length of the fixed-length "sample" strings: an NTU id has 20 characters; a sequence's key
// (sequences/sequence_catalog.hpp) at most 20, NUL-padded.
inline constexpr std::size_t kSampleIdLength = 20;

// Side S of materialised views (the augmentation's default output size).
inline constexpr int kViewSize = 224;

class ShardWriter {
 public:
  // Creates partial_path(target) (DataError if it cannot). target's directory must exist. The
  // shard takes from `build` its frame size (height x width), deflate level and views (> 0:
  // datasets view_rgb [N, views, 2, S, S, 3] and view_depth [N, views, 2, S, S]), and records
  // delta_t, seed, mode and registration as attributes, with `first_plan_pair`, the plan index of
  // the first pair it may hold.
  ShardWriter(std::filesystem::path target, const BuildParameters& build, std::int64_t first_plan_pair = 0);
  ~ShardWriter();  // without finish(): closes and removes the partial file
  ShardWriter(const ShardWriter&) = delete;
  ShardWriter& operator=(const ShardWriter&) = delete;

  // Appends one pair; DataError naming the sample when a frame has the wrong size or type, or
  // the sample id is empty or longer than 20 characters.
  void append(const PairRecord& pair);
  // Appends a pair encoded by encode_pair() with this shard's size and deflate level (and, when
  // the layout has views, its view chunks; DataError when they are missing).
  void append(const EncodedPair& pair);
  std::size_t pairs() const;
  // Writes the metadata datasets, closes the file and renames it to the target.
  void finish();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace timclr::shards
