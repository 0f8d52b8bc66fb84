#pragma once
// Fast 16-bit depth PNG encoding for the generators: each row filtered with PNG's Sub filter
// (depth is smooth along a row) and compressed by libdeflate at level 1, instead of OpenCV's
// encoder, which tries five filters per row and compresses with zlib (under callgrind, on a
// 320x180 `synth ntu` sample, a frame's two depth PNGs were about half of all its instructions
// through OpenCV and a third here). A standard PNG: any reader (OpenCV, libpng, PIL) reads it
// back bit for bit.
#include <filesystem>
#include <string>

#include <opencv2/core.hpp>

namespace timclr::depth {

// The PNG bytes of a CV_16UC1 image (grayscale, 16 bits). DataError on another type.
std::string encode_depth_png(const cv::Mat& depth);

// Writes encode_depth_png(depth) to `path`; DataError naming the file when it cannot be written.
void write_depth_png(const std::filesystem::path& path, const cv::Mat& depth);

}  // namespace timclr::depth
