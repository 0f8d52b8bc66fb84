#pragma once
// One pair shard opened for reading (layout: schemas/pair-shards.md). Not thread-safe on its
// own: ShardReader serialises access. The metadata datasets are read once, at open.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "libdata/shards/h5.hpp"
#include "libdata/shards/pair_record.hpp"

namespace timclr::shards {

// Bounds on what a shard's own header may claim, checked before anything is allocated from it:
// a forged or never-written shard must not make a reader allocate gigabytes.
inline constexpr std::uint64_t kMaxShardPairs = std::uint64_t{1} << 20;
inline constexpr int kMaxFrameSide = 16384;

class PairShardFile {
 public:
  // Opens the file and checks the layout: datasets present with the right types, shapes that
  // agree with each other and with the height/width attributes. Before reading the metadata it
  // checks the pair count against `expected_pairs` (the manifest's; < 0: unknown), against
  // kMaxShardPairs and against the bytes the frames actually occupy, and the frame size against
  // kMaxFrameSide. DataError naming the file.
  explicit PairShardFile(const std::filesystem::path& path, std::int64_t expected_pairs = -1);

  std::size_t size() const { return meta_.size(); }
  int height() const { return height_; }
  int width() const { return width_; }
  const PairMeta& meta(std::size_t row) const { return meta_.at(row); }
  // The stored bytes of pair `row` (I/O only, the part that needs HDF5's lock) ...
  struct StoredPair {
    std::size_t row = 0;
    std::vector<std::uint8_t> rgb, depth;  // filtered chunk bytes; empty when read through HDF5 below
    PairRecord decoded;                    // filled already when the pipeline is not ours to decode
  };
  StoredPair read_stored(std::size_t row) const;
  // ... and their decoding (inflate + un-shuffle), safe to run on any thread without the lock.
  PairRecord decode(StoredPair stored) const;
  // Pair `row` with its frames (read_stored + decode); DataError naming the file and row on failure.
  PairRecord read(std::size_t row) const { return decode(read_stored(row)); }
  const h5::Handle& file() const { return file_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  h5::Handle file_, rgb_, depth_;
  int height_ = 0, width_ = 0;
  bool direct_ = false;  // both datasets filter as [shuffle] + [deflate]: read chunks and decode them ourselves
  bool rgb_deflated_ = false, depth_deflated_ = false;
  std::vector<PairMeta> meta_;
};

}  // namespace timclr::shards
