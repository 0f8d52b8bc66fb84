#pragma once
// Fast 16-bit depth PNG encoding for the generators: each row filtered with PNG's Sub filter
// (depth is smooth along a row) and compressed by libdeflate at level 1, instead of OpenCV's
// encoder, which tries five filters per row and compresses with zlib (3x the time of a whole
// `synth ntu` frame, measured in schemas/synth-ntu.md). A standard PNG: any reader (OpenCV,
// libpng, h5py's users' PIL) reads it back bit for bit.
#include <filesystem>
#include <string>

#include <opencv2/core.hpp>

namespace timclr::depth {

// The PNG bytes of a CV_16UC1 image (grayscale, 16 bits). DataError on another type.
std::string encode_depth_png(const cv::Mat& depth);

// Writes encode_depth_png(depth) to `path`; DataError naming the file when it cannot be written.
void write_depth_png(const std::filesystem::path& path, const cv::Mat& depth);

}  // namespace timclr::depth
