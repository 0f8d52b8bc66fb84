#pragma once
// 16-bit depth frames (PNG, millimetres, 0 = no reading), read with OpenCV and validated.
#include <filesystem>
#include <string>

#include <opencv2/core.hpp>

namespace timclr::depth {

inline const cv::Size kKinectDepthSize{512, 424};

// Reads a single-channel 16-bit PNG. DataError naming the file, frame and sample when it is
// missing, unreadable, not 16-bit single-channel (an 8-bit jet preview, say), or not
// `expected_size` (pass {} to accept any size).
cv::Mat read_depth_frame(const std::filesystem::path& path, const std::string& sample = {}, long frame = -1,
                         cv::Size expected_size = kKinectDepthSize);

}  // namespace timclr::depth
