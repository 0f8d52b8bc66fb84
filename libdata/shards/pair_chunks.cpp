#include "libdata/shards/pair_chunks.hpp"

#include <libdeflate.h>

#include <memory>

#include "libdata/core/error.hpp"
#include "libdata/shards/shard_writer.hpp"

namespace timclr::shards {
namespace {

void check_frame(const cv::Mat& m, int type, int height, int width, const PairMeta& meta, int which, const char* name) {
  if (m.type() != type || m.rows != height || m.cols != width)
    fail(Where::in_sample(meta.sample, which == 0 ? meta.t1 : meta.t2),
         std::string(name) + " frame is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) + " of type " +
             std::to_string(m.type()) + ", the shard expects " + std::to_string(width) + "x" + std::to_string(height) +
             " of type " + std::to_string(type));
}

// The frames as one chunk row [F, H, W, C], byte-shuffled like HDF5's shuffle filter: byte j
// of every element first for j = 0 .. element size - 1 (a no-op for 1-byte elements).
std::vector<std::uint8_t> shuffled_row(const std::vector<cv::Mat>& frames) {
  const std::size_t element = frames[0].elemSize1();
  const std::size_t frame_bytes = frames[0].total() * frames[0].elemSize();
  std::vector<std::uint8_t> row(frames.size() * frame_bytes);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const cv::Mat dense = frames[k].isContinuous() ? frames[k] : frames[k].clone();
    std::copy_n(dense.data, frame_bytes, row.data() + k * frame_bytes);
  }
  if (element == 1) return row;
  std::vector<std::uint8_t> out(row.size());
  const std::size_t n = row.size() / element;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < element; ++j) out[j * n + i] = row[i * element + j];
  return out;
}

std::vector<std::uint8_t> deflate(const std::vector<std::uint8_t>& in, int level) {
  if (level <= 0) return in;
  // libdeflate writes the zlib format of HDF5's deflate filter (h5py reads it unaided), faster
  // and smaller than zlib at the same level. One compressor per thread and level.
  struct Compressor {
    int level = -1;
    std::unique_ptr<libdeflate_compressor, decltype(&libdeflate_free_compressor)> handle{nullptr,
                                                                                         &libdeflate_free_compressor};
  };
  thread_local Compressor c;
  if (c.level != level) {
    c.handle.reset(libdeflate_alloc_compressor(level));
    c.level = level;
  }
  if (!c.handle) fail("deflate level " + std::to_string(level) + " is not available (0-9)");
  std::vector<std::uint8_t> out(libdeflate_zlib_compress_bound(c.handle.get(), in.size()));
  const std::size_t size = libdeflate_zlib_compress(c.handle.get(), in.data(), in.size(), out.data(), out.size());
  if (size == 0) fail("deflate compression failed");
  out.resize(size);
  return out;
}

}  // namespace

std::vector<std::uint8_t> encode_chunk(const std::vector<cv::Mat>& frames, int deflate_level) {
  return deflate(shuffled_row(frames), deflate_level);
}

void decode_chunk(const std::vector<std::uint8_t>& chunk, bool deflated, std::size_t element_size, std::uint8_t* out,
                  std::size_t out_bytes) {
  std::vector<std::uint8_t> plain;
  const std::vector<std::uint8_t>* shuffled = &chunk;
  if (deflated) {
    // libdeflate reads the zlib streams of HDF5's deflate filter about twice as fast as zlib.
    thread_local std::unique_ptr<libdeflate_decompressor, decltype(&libdeflate_free_decompressor)> inflater(
        libdeflate_alloc_decompressor(), &libdeflate_free_decompressor);
    plain.resize(out_bytes);
    std::size_t size = 0;
    if (!inflater ||
        libdeflate_zlib_decompress(inflater.get(), chunk.data(), chunk.size(), plain.data(), out_bytes, &size) !=
            LIBDEFLATE_SUCCESS ||
        size != out_bytes)
      fail("corrupt chunk: it does not inflate to " + std::to_string(out_bytes) + " bytes");
    shuffled = &plain;
  } else if (chunk.size() != out_bytes) {
    fail("corrupt chunk: " + std::to_string(chunk.size()) + " bytes, expected " + std::to_string(out_bytes));
  }
  const std::size_t n = out_bytes / element_size;
  if (element_size == 1) {
    std::copy_n(shuffled->data(), out_bytes, out);
    return;
  }
  for (std::size_t j = 0; j < element_size; ++j) {
    const std::uint8_t* plane = shuffled->data() + j * n;
    for (std::size_t i = 0; i < n; ++i) out[i * element_size + j] = plane[i];
  }
}

EncodedPair encode_pair(const PairRecord& pair, int height, int width, int deflate_level) {
  if (pair.meta.sample.empty() || pair.meta.sample.size() > kSampleIdLength ||
      pair.meta.sample.find('\0') != std::string::npos)
    fail(Where::in_sample(pair.meta.sample),
         "sample id must have 1 to 20 characters (NTU's SsssCcccPpppRrrrAaaa, or a sequence's key)");
  for (int k = 0; k < 2; ++k) {
    check_frame(pair.rgb[k], CV_8UC3, height, width, pair.meta, k, "rgb");
    check_frame(pair.depth[k], CV_16UC1, height, width, pair.meta, k, "depth");
  }
  EncodedPair out;
  out.rgb = encode_chunk({pair.rgb[0], pair.rgb[1]}, deflate_level);
  out.depth = encode_chunk({pair.depth[0], pair.depth[1]}, deflate_level);
  out.meta = pair.meta;
  return out;
}

}  // namespace timclr::shards
