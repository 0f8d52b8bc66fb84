#include "libdata/shards/shard_reader.hpp"

#include <algorithm>
#include <numeric>

#include "libdata/core/error.hpp"
#include "libdata/shards/shard_file.hpp"

namespace timclr::shards {

ShardReader::ShardReader(const std::filesystem::path& cache_dir) : manifest_(Manifest::load(cache_dir)) {
  const std::string where = (cache_dir / kManifestName).string();
  if (!manifest_.complete)
    fail({where}, "the cache build is not complete: re-run the same `timclr pairs build` command to finish it");
  offsets_.push_back(0);
  for (const ShardEntry& entry : manifest_.shards) {
    auto file = std::make_unique<PairShardFile>(cache_dir / entry.file, entry.pairs);
    if (static_cast<std::int64_t>(file->size()) != entry.pairs)
      fail({file->path()},
           "holds " + std::to_string(file->size()) + " pairs, the manifest says " + std::to_string(entry.pairs));
    if (file->height() != manifest_.parameters.height || file->width() != manifest_.parameters.width)
      fail({file->path()}, "frame size differs from the manifest's parameters");
    offsets_.push_back(offsets_.back() + entry.pairs);
    files_.push_back(std::move(file));
  }
}

ShardReader::~ShardReader() = default;

std::pair<std::size_t, std::size_t> ShardReader::locate(std::size_t i) const {
  if (i >= size())
    fail("pair index " + std::to_string(i) + " out of range: the cache holds " + std::to_string(size()) + " pairs");
  const auto it = std::upper_bound(offsets_.begin(), offsets_.end(), static_cast<std::int64_t>(i));
  const auto shard = static_cast<std::size_t>(it - offsets_.begin() - 1);
  return {shard, i - static_cast<std::size_t>(offsets_[shard])};
}

PairRecord ShardReader::read(std::size_t i) const {
  const auto [shard, row] = locate(i);
  PairShardFile::StoredPair stored;
  {
    const auto lock = h5::lock_library();  // HDF5 serialises every call; keep only the I/O in here
    stored = files_[shard]->read_stored(row);
  }
  return files_[shard]->decode(std::move(stored));
}

const PairMeta& ShardReader::meta(std::size_t i) const {
  const auto [shard, row] = locate(i);
  return files_[shard]->meta(row);
}

std::vector<PairRecord> ShardReader::read_batch(const std::vector<std::size_t>& indices) const {
  std::vector<std::size_t> order(indices.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return indices[a] < indices[b]; });
  std::vector<PairShardFile::StoredPair> stored(indices.size());
  {
    const auto lock = h5::lock_library();
    for (std::size_t k : order) stored[k] = files_[locate(indices[k]).first]->read_stored(locate(indices[k]).second);
  }
  std::vector<PairRecord> out(indices.size());
  for (std::size_t k = 0; k < indices.size(); ++k)
    out[k] = files_[locate(indices[k]).first]->decode(std::move(stored[k]));
  return out;
}

}  // namespace timclr::shards
