#include "libdata/depth/depth_png.hpp"

#include <libdeflate.h>

#include <cstdint>
#include <fstream>
#include <memory>
#include <vector>

#include "libdata/core/error.hpp"

namespace timclr::depth {

namespace {

void put32(std::string& out, std::uint32_t v) {
  for (int shift : {24, 16, 8, 0}) out.push_back(static_cast<char>((v >> shift) & 0xff));
}

// A chunk: length, type, data, CRC-32 of type and data (PNG specification, section 5.3).
void chunk(std::string& out, const char type[4], const std::uint8_t* data, std::size_t size) {
  put32(out, static_cast<std::uint32_t>(size));
  const std::size_t start = out.size();
  out.append(type, 4);
  if (size) out.append(reinterpret_cast<const char*>(data), size);
  put32(out, libdeflate_crc32(0, out.data() + start, size + 4));
}

}  // namespace

std::string encode_depth_png(const cv::Mat& depth) {
  if (depth.type() != CV_16UC1 || depth.empty()) fail("encode_depth_png: the image is not 16-bit single-channel");
  const auto w = static_cast<std::size_t>(depth.cols), h = static_cast<std::size_t>(depth.rows);
  // Scanlines: a filter byte (1 = Sub) and the row's big-endian samples minus their left neighbour's.
  std::vector<std::uint8_t> raw(h * (1 + 2 * w));
  for (std::size_t y = 0; y < h; ++y) {
    const auto* in = depth.ptr<std::uint16_t>(static_cast<int>(y));
    std::uint8_t* row = raw.data() + y * (1 + 2 * w);
    row[0] = 1;
    std::uint16_t left = 0;
    for (std::size_t x = 0; x < w; ++x) {
      const std::uint16_t v = in[x];
      row[1 + 2 * x] = static_cast<std::uint8_t>((v >> 8) - (left >> 8));
      row[2 + 2 * x] = static_cast<std::uint8_t>((v & 0xff) - (left & 0xff));
      left = v;
    }
  }
  thread_local std::unique_ptr<libdeflate_compressor, decltype(&libdeflate_free_compressor)> compressor{
      libdeflate_alloc_compressor(1), &libdeflate_free_compressor};
  if (!compressor) fail("encode_depth_png: libdeflate could not start");
  std::vector<std::uint8_t> idat(libdeflate_zlib_compress_bound(compressor.get(), raw.size()));
  const std::size_t size = libdeflate_zlib_compress(compressor.get(), raw.data(), raw.size(), idat.data(), idat.size());
  if (size == 0) fail("encode_depth_png: compression failed");
  std::string out("\x89PNG\r\n\x1a\n", 8);
  std::uint8_t ihdr[13] = {0, 0, 0, 0, 0, 0, 0, 0, 16, 0, 0, 0, 0};  // 16-bit grayscale, no interlace
  for (int i = 0; i < 4; ++i) {
    ihdr[i] = static_cast<std::uint8_t>(w >> (24 - 8 * i));
    ihdr[4 + i] = static_cast<std::uint8_t>(h >> (24 - 8 * i));
  }
  chunk(out, "IHDR", ihdr, sizeof ihdr);
  chunk(out, "IDAT", idat.data(), size);
  chunk(out, "IEND", nullptr, 0);
  return out;
}

void write_depth_png(const std::filesystem::path& path, const cv::Mat& depth) {
  const std::string bytes = encode_depth_png(depth);
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  f.close();
  if (!f) fail(Where(path.string()), "cannot write the depth frame");
}

}  // namespace timclr::depth
