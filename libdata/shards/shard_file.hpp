#pragma once
// One pair shard opened for reading (layout: schemas/pair-shards.md). Not thread-safe on its
// own: ShardReader serialises access. The metadata datasets are read once, at open.
#include <filesystem>
#include <string>
#include <vector>

#include "libdata/shards/h5.hpp"
#include "libdata/shards/pair_record.hpp"

namespace timclr::shards {

class PairShardFile {
 public:
  // Opens the file and checks the layout: datasets present with the right types, shapes that
  // agree with each other and with the height/width attributes. DataError naming the file.
  explicit PairShardFile(const std::filesystem::path& path);

  std::size_t size() const { return meta_.size(); }
  int height() const { return height_; }
  int width() const { return width_; }
  const PairMeta& meta(std::size_t row) const { return meta_.at(row); }
  // Pair `row` with its frames; DataError naming the file and row on a failed read.
  PairRecord read(std::size_t row) const;
  const h5::Handle& file() const { return file_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  h5::Handle file_, rgb_, depth_;
  int height_ = 0, width_ = 0;
  std::vector<PairMeta> meta_;
};

}  // namespace timclr::shards
