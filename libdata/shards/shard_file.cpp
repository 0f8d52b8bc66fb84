#include "libdata/shards/shard_file.hpp"

#include "libdata/core/error.hpp"
#include "libdata/shards/pair_chunks.hpp"
#include "libdata/shards/shard_writer.hpp"

namespace timclr::shards {
namespace {

void expect_type(const h5::Handle& dataset, H5T_class_t cls, std::size_t bytes, const char* expected) {
  const h5::ElementType type = h5::element_type(dataset);
  if (type.type_class != cls || type.bytes != bytes)
    fail({dataset.what()}, std::string("expected ") + expected + " elements");
}

void expect_dims(const h5::Handle& dataset, const std::vector<hsize_t>& expected) {
  if (h5::dims(dataset) != expected) {
    std::string shape;
    for (hsize_t d : expected) shape += (shape.empty() ? "" : ",") + std::to_string(d);
    fail({dataset.what()}, "expected shape [" + shape + "]");
  }
}

std::vector<std::int32_t> read_ints(const h5::Handle& file, const char* name, std::size_t n) {
  h5::Handle d = h5::open_dataset(file, name);
  expect_type(d, H5T_INTEGER, 4, "int32");
  expect_dims(d, {n});
  std::vector<std::int32_t> values(n);
  if (n > 0) h5::read_rows(d, H5T_NATIVE_INT32, 0, n, values.data());
  return values;
}

// The plan index of each pair; all -1 for shards written before the dataset existed.
std::vector<std::int64_t> read_plan_pairs(const h5::Handle& file, std::size_t n) {
  std::vector<std::int64_t> values(n, -1);
  if (!h5::exists(file, "plan_pair")) return values;
  h5::Handle d = h5::open_dataset(file, "plan_pair");
  expect_type(d, H5T_INTEGER, 8, "int64");
  expect_dims(d, {n});
  if (n > 0) h5::read_rows(d, H5T_NATIVE_INT64, 0, n, values.data());
  return values;
}

// The header's pair count, refused before it sizes any buffer.
void check_claimed_pairs(const std::string& path, const h5::Handle& rgb, hsize_t n, std::int64_t expected) {
  if (expected >= 0 && n != static_cast<hsize_t>(expected))
    fail({path}, "holds " + std::to_string(n) + " pairs, the manifest says " + std::to_string(expected));
  if (n > kMaxShardPairs)
    fail({path}, "claims " + std::to_string(n) + " pairs, more than a shard may hold (" +
                     std::to_string(kMaxShardPairs) + "): forged or corrupt");
  // Every pair's frames are one stored chunk of at least one byte.
  const hsize_t stored = h5::storage_bytes(rgb);
  if (stored < n)
    fail({path}, "claims " + std::to_string(n) + " pairs but its frames occupy " + std::to_string(stored) +
                     " bytes: forged or never written");
}

}  // namespace

PairShardFile::PairShardFile(const std::filesystem::path& path, std::int64_t expected_pairs) : path_(path.string()) {
  file_ = h5::open_file(path);
  const std::int64_t height = h5::int_attribute(file_, "height"), width = h5::int_attribute(file_, "width");
  if (height < 1 || height > kMaxFrameSide || width < 1 || width > kMaxFrameSide)
    fail({path_}, "frame size " + std::to_string(width) + "x" + std::to_string(height) + " outside 1.." +
                      std::to_string(kMaxFrameSide));
  height_ = static_cast<int>(height);
  width_ = static_cast<int>(width);
  const auto version = h5::int_attribute(file_, "format_version");
  if (version != kPairShardFormatVersion)
    fail({path_}, "shard format_version " + std::to_string(version) + " is not supported");
  rgb_ = h5::open_dataset(file_, "rgb");
  depth_ = h5::open_dataset(file_, "depth");
  expect_type(rgb_, H5T_INTEGER, 1, "uint8");
  expect_type(depth_, H5T_INTEGER, 2, "uint16");
  const hsize_t n = h5::dims(rgb_).empty() ? 0 : h5::dims(rgb_)[0];
  const auto h = static_cast<hsize_t>(height_), w = static_cast<hsize_t>(width_);
  expect_dims(rgb_, {n, 2, h, w, 3});
  expect_dims(depth_, {n, 2, h, w});
  check_claimed_pairs(path_, rgb_, n, expected_pairs);

  // Chunks of exactly one pair filtered as [shuffle] [+ deflate] are what ShardWriter writes;
  // those are read raw and decoded outside HDF5's lock. Anything else goes through H5Dread.
  auto pipeline = [](const h5::Handle& d, bool& deflated) {
    const auto f = h5::filters(d);
    deflated = f.size() == 2 && f[1] == H5Z_FILTER_DEFLATE;
    return !f.empty() && f[0] == H5Z_FILTER_SHUFFLE && (f.size() == 1 || deflated);
  };
  direct_ = pipeline(rgb_, rgb_deflated_) && pipeline(depth_, depth_deflated_);

  h5::Handle samples = h5::open_dataset(file_, "sample");
  expect_dims(samples, {n});
  h5::Handle string_type = h5::fixed_string_type(kSampleIdLength);
  std::string packed(n * kSampleIdLength, '\0');
  if (n > 0) h5::read_rows(samples, string_type.id(), 0, n, packed.data());
  const char* names[] = {"t1", "t2", "setup", "camera", "performer", "replication", "action"};
  std::vector<std::vector<std::int32_t>> columns;
  for (const char* name : names) columns.push_back(read_ints(file_, name, n));
  const std::vector<std::int64_t> plan_pairs = read_plan_pairs(file_, n);
  meta_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    PairMeta& m = meta_[i];
    m.sample = packed.substr(i * kSampleIdLength, kSampleIdLength);
    m.sample.erase(std::min(m.sample.find('\0'), m.sample.size()));  // a sequence key shorter than 20
    m.t1 = columns[0][i];
    m.t2 = columns[1][i];
    m.setup = columns[2][i];
    m.camera = columns[3][i];
    m.performer = columns[4][i];
    m.replication = columns[5][i];
    m.action = columns[6][i];
    m.plan_pair = plan_pairs[i];
  }
}

PairShardFile::StoredPair PairShardFile::read_stored(std::size_t row) const {
  if (row >= meta_.size())
    fail({path_}, "pair row " + std::to_string(row) + " out of range (" + std::to_string(meta_.size()) + " pairs)");
  StoredPair stored;
  stored.row = row;
  try {
    if (direct_) {
      std::uint32_t rgb_mask = 0, depth_mask = 0;
      stored.rgb = h5::read_chunk(rgb_, {row, 0, 0, 0, 0}, &rgb_mask);
      stored.depth = h5::read_chunk(depth_, {row, 0, 0, 0}, &depth_mask);
      if (rgb_mask != 0 || depth_mask != 0) fail("chunk stored with a filter skipped (not written by timclr?)");
      return stored;
    }
    // Any other filter pipeline: let HDF5 decode it (under the caller's lock).
    PairRecord& pair = stored.decoded;
    pair.meta = meta_[row];
    cv::Mat rgb(2 * height_, width_, CV_8UC3), depth(2 * height_, width_, CV_16UC1);
    h5::read_rows(rgb_, H5T_NATIVE_UINT8, row, 1, rgb.data);
    h5::read_rows(depth_, H5T_NATIVE_UINT16, row, 1, depth.data);
    for (int k = 0; k < 2; ++k) {
      pair.rgb[k] = rgb.rowRange(k * height_, (k + 1) * height_);
      pair.depth[k] = depth.rowRange(k * height_, (k + 1) * height_);
    }
  } catch (const DataError& e) {
    fail({path_}, "pair row " + std::to_string(row) + " (sample " + meta_[row].sample + "): " + e.what());
  }
  return stored;
}

PairRecord PairShardFile::decode(StoredPair stored) const {
  if (!direct_) return std::move(stored.decoded);
  PairRecord pair;
  pair.meta = meta_[stored.row];
  // Both frames of a pair share one buffer; each Mat is a view of its half.
  cv::Mat rgb(2 * height_, width_, CV_8UC3), depth(2 * height_, width_, CV_16UC1);
  try {
    decode_chunk(stored.rgb, rgb_deflated_, 1, rgb.data, rgb.total() * rgb.elemSize());
    decode_chunk(stored.depth, depth_deflated_, 2, depth.data, depth.total() * depth.elemSize());
  } catch (const DataError& e) {
    fail({path_}, "pair row " + std::to_string(stored.row) + " (sample " + pair.meta.sample + "): " + e.what());
  }
  for (int k = 0; k < 2; ++k) {
    pair.rgb[k] = rgb.rowRange(k * height_, (k + 1) * height_);
    pair.depth[k] = depth.rowRange(k * height_, (k + 1) * height_);
  }
  return pair;
}

}  // namespace timclr::shards
