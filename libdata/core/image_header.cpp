#include "libdata/core/image_header.hpp"

#include <algorithm>
#include <fstream>
#include <string>

namespace timclr {

namespace {

std::uint32_t be16(const unsigned char* p) { return (std::uint32_t{p[0]} << 8) | p[1]; }
std::uint32_t be32(const unsigned char* p) { return (be16(p) << 16) | be16(p + 2); }
std::uint32_t le16(const unsigned char* p) { return (std::uint32_t{p[1]} << 8) | p[0]; }
std::uint32_t le32(const unsigned char* p) { return (le16(p + 2) << 16) | le16(p); }

// Signature, length, "IHDR", width, height, bit depth, colour type.
ImageHeader png_header(const unsigned char* h, std::size_t n, const std::string& shown, const Where& where) {
  if (n < 26 || std::string(reinterpret_cast<const char*>(h + 12), 4) != "IHDR")
    fail(where, "PNG " + shown + " has a truncated or damaged IHDR header");
  static const int channels_of[7] = {1, 0, 3, 1, 2, 0, 4};
  ImageHeader r;
  r.known = true, r.format = "png";
  r.width = be32(h + 16), r.height = be32(h + 20), r.bit_depth = h[24];
  r.channels = h[25] <= 6 ? channels_of[h[25]] : 0;
  return r;
}

// Walks the marker segments up to the first start-of-frame (SOF0..SOF15 but DHT, JPG, DAC).
ImageHeader jpeg_header(std::ifstream& in, const std::string& shown, const Where& where) {
  in.seekg(2);
  unsigned char m[2], len[2], sof[6];
  while (in.read(reinterpret_cast<char*>(m), 2)) {
    if (m[0] != 0xFF) break;
    while (m[1] == 0xFF && in.read(reinterpret_cast<char*>(m + 1), 1)) {
    }
    const unsigned marker = m[1];
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD8)) continue;  // no length field
    if (marker == 0xD9 || marker == 0xDA) break;                         // end or scan before any SOF
    if (!in.read(reinterpret_cast<char*>(len), 2) || be16(len) < 2) break;
    const bool is_sof = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (is_sof) {
      if (be16(len) < 8 || !in.read(reinterpret_cast<char*>(sof), 6)) break;
      ImageHeader r;
      r.known = true, r.format = "jpeg";
      r.bit_depth = sof[0], r.height = be16(sof + 1), r.width = be16(sof + 3), r.channels = sof[5];
      return r;
    }
    in.seekg(be16(len) - 2, std::ios::cur);
  }
  fail(where, "JPEG " + shown + " has no readable frame header (truncated or damaged)");
}

// BITMAPINFOHEADER and later (width and height int32, negative height: top-down), or the old
// 12-byte core header (uint16 sizes).
ImageHeader bmp_header(const unsigned char* h, std::size_t n, const std::string& shown, const Where& where) {
  if (n < 26) fail(where, "BMP " + shown + " has a truncated header");
  const std::uint32_t info = le32(h + 14);
  ImageHeader r;
  r.known = true, r.format = "bmp";
  if (info == 12) {
    r.width = le16(h + 18), r.height = le16(h + 20), r.bit_depth = static_cast<int>(le16(h + 24));
  } else if (info >= 40 && n >= 30) {
    r.width = static_cast<std::int32_t>(le32(h + 18));
    r.height = static_cast<std::int32_t>(le32(h + 22));
    if (r.height < 0) r.height = -r.height;
    r.bit_depth = static_cast<int>(le16(h + 28));
  } else {
    fail(where, "BMP " + shown + " has an unknown or truncated info header");
  }
  r.channels = r.bit_depth == 32 ? 4 : r.bit_depth == 8 ? 1 : 3;
  r.bit_depth = 8;
  return r;
}

}  // namespace

ImageHeader read_image_header(const std::filesystem::path& path, const Where& where) {
  const std::string shown = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(where, "missing image " + shown);
  unsigned char h[32] = {};
  in.read(reinterpret_cast<char*>(h), sizeof h);
  const auto n = static_cast<std::size_t>(in.gcount());
  in.clear();
  static const unsigned char png[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (n >= 8 && std::equal(png, png + 8, h)) return png_header(h, n, shown, where);
  if (n >= 3 && h[0] == 0xFF && h[1] == 0xD8 && h[2] == 0xFF) return jpeg_header(in, shown, where);
  if (n >= 2 && h[0] == 'B' && h[1] == 'M') return bmp_header(h, n, shown, where);
  return {};
}

bool plausible_image_size(std::int64_t width, std::int64_t height) {
  return width > 0 && height > 0 && width <= kMaxImageSide && height <= kMaxImageSide &&
         width * height <= kMaxImagePixels;
}

ImageHeader check_image_header(const std::filesystem::path& path, const Where& where) {
  const ImageHeader h = read_image_header(path, where);
  if (h.known && !plausible_image_size(h.width, h.height))
    fail(where, "image " + path.string() + " claims " + std::to_string(h.width) + "x" + std::to_string(h.height) +
                    " pixels in its header; timclr reads at most " + std::to_string(kMaxImageSide) + " per side and " +
                    std::to_string(kMaxImagePixels) + " in all (a damaged or forged header?)");
  return h;
}

}  // namespace timclr
