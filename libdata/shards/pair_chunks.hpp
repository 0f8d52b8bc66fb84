#pragma once
// A pair encoded as the two HDF5 chunks it occupies in a shard (rgb and depth rows, shuffled and
// deflated exactly as the datasets' filter pipeline would). Encoding is pure and thread-safe, so
// the build pipeline compresses on every core and the single writer only copies chunks into the
// file (H5Dwrite_chunk).
#include <cstdint>
#include <vector>

#include "libdata/shards/pair_record.hpp"

namespace timclr::shards {

struct EncodedPair {
  std::vector<std::uint8_t> rgb, depth;            // filtered chunk bytes
  std::vector<std::uint8_t> view_rgb, view_depth;  // materialised views (--views), else empty
  PairMeta meta;
};

// One chunk holding `frames` back to back (all of one type and size), byte-shuffled like HDF5's
// shuffle filter and zlib-compressed at `deflate_level` (0 = shuffle only).
std::vector<std::uint8_t> encode_chunk(const std::vector<cv::Mat>& frames, int deflate_level);

// The inverse of encode_chunk: inflates (when `deflated`) and un-shuffles `chunk` into exactly
// `out_bytes` bytes at `out`. DataError when the bytes do not decode to that size (a corrupt chunk).
void decode_chunk(const std::vector<std::uint8_t>& chunk, bool deflated, std::size_t element_size, std::uint8_t* out,
                  std::size_t out_bytes);

// Validates the frames (CV_8UC3 / CV_16UC1 of height x width; DataError naming sample and frame
// otherwise), then byte-shuffles and, when deflate_level > 0, zlib-compresses each chunk.
EncodedPair encode_pair(const PairRecord& pair, int height, int width, int deflate_level);

}  // namespace timclr::shards
