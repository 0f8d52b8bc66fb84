#pragma once
// Writes one HDF5 pair shard (layout: schemas/pair-shards.md). Pairs are appended one by one;
// the file lives under partial_path(target) until finish() renames it into place, so a crash
// never leaves a file that looks complete. Equal pairs appended in the same order give
// byte-identical files (no timestamps), which is what lets a resumed build match a clean one.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "libdata/shards/pair_chunks.hpp"
#include "libdata/shards/pair_record.hpp"

namespace timclr::shards {

inline constexpr std::int64_t kPairShardFormatVersion = 1;
// zlib level for rgb/depth, chosen by measurement (see schemas/pair-shards.md, "Compression").
inline constexpr int kDefaultDeflateLevel = 1;
// Length of the fixed-length "sample" strings: an NTU id has 20 characters.
inline constexpr std::size_t kSampleIdLength = 20;

struct ShardAttributes {
  std::int64_t delta_t = 50;
  std::int64_t seed = 0;
  std::string mode = "combined";
  std::string registration;          // digest of the registration table used
  std::int64_t first_plan_pair = 0;  // plan index of the first pair this shard may hold
};

struct ShardLayout {
  int height = 0, width = 0;  // every frame of the shard has this size
  int deflate_level = kDefaultDeflateLevel;
  int views = 0;        // > 0: datasets view_rgb [N, views, 2, S, S, 3] and view_depth [N, views, 2, S, S]
  int view_size = 224;  // S
};

class ShardWriter {
 public:
  // Creates partial_path(target) (DataError if it cannot). target's directory must exist.
  ShardWriter(std::filesystem::path target, const ShardLayout& layout, const ShardAttributes& attributes);
  ~ShardWriter();  // without finish(): closes and removes the partial file
  ShardWriter(const ShardWriter&) = delete;
  ShardWriter& operator=(const ShardWriter&) = delete;

  // Appends one pair; DataError naming the sample when a frame has the wrong size or type, or
  // the sample id is not 20 characters.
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
