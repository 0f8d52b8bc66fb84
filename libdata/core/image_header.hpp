#pragma once
// An image file's own header, read before any decoder allocates by it. A PNG's IHDR or a
// JPEG's SOF can claim 65535 x 65535 pixels in a file of a few bytes; OpenCV would allocate
// the whole frame (up to 2^30 pixels by its default limit) before finding the data missing.
// timclr reads the header itself and refuses sizes no RGB-D camera produces.
// Formats other than PNG, JPEG and BMP are not parsed here: for them only OpenCV's own limit
// (OPENCV_IO_MAX_IMAGE_PIXELS, read once when OpenCV loads) bounds the allocation.
#include <cstdint>
#include <filesystem>

#include "libdata/core/error.hpp"

namespace timclr {

// At most this many pixels per side and in all (8192 x 8192): the largest decoded frame is
// then 384 MiB (16-bit, 3 channels); full HD is 2 M pixels.
inline constexpr std::int64_t kMaxImageSide = 16384;
inline constexpr std::int64_t kMaxImagePixels = std::int64_t{1} << 26;

struct ImageHeader {
  bool known = false;       // false: not PNG, JPEG or BMP (the fields below are then 0)
  const char* format = "";  // "png", "jpeg", "bmp" or ""
  std::int64_t width = 0, height = 0;
  int bit_depth = 0;  // bits per channel
  int channels = 0;   // 0 when the header names no channel layout timclr knows
};

// The size and pixel format a PNG (IHDR), JPEG (first SOF) or BMP header claims, read
// without decoding. DataError naming `where` and the file when it cannot be opened or when a
// PNG/JPEG/BMP signature is followed by a truncated or damaged header.
ImageHeader read_image_header(const std::filesystem::path& path, const Where& where);

// read_image_header, then a DataError naming `where` and the file when the claimed size is 0
// or beyond kMaxImageSide / kMaxImagePixels. Call it before cv::imread on a file timclr did not
// write.
ImageHeader check_image_header(const std::filesystem::path& path, const Where& where);

// True when a width x height image is within kMaxImageSide and kMaxImagePixels (and not empty).
bool plausible_image_size(std::int64_t width, std::int64_t height);

}  // namespace timclr
