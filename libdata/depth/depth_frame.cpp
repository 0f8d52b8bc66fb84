#include "libdata/depth/depth_frame.hpp"

#include <opencv2/imgcodecs.hpp>

#include "libdata/core/error.hpp"
#include "libdata/core/image_header.hpp"

namespace timclr::depth {

cv::Mat read_depth_frame(const std::filesystem::path& path, const std::string& sample, long frame,
                         cv::Size expected_size) {
  const Where where(path.string(), -1, frame, sample);
  if (!std::filesystem::exists(path)) fail(where, "depth frame is missing");
  check_image_header(path, where);  // before the decoder allocates by the header
  cv::Mat depth;
  try {
    depth = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {  // the codec's error is about this file: a DataError, like the others
    fail(where, "OpenCV cannot decode depth image: " + e.msg);
  }
  if (depth.empty()) fail(where, "cannot decode depth image (truncated or not an image)");
  if (depth.depth() != CV_16U || depth.channels() != 1) {
    fail(where, "depth image must be 16-bit single-channel millimetres, got " + std::to_string(8 * depth.elemSize1()) +
                    "-bit with " + std::to_string(depth.channels()) + " channel(s) (a colour-mapped preview?)");
  }
  if (expected_size.area() > 0 && depth.size() != expected_size) {
    fail(where, "depth image is " + std::to_string(depth.cols) + "x" + std::to_string(depth.rows) + ", expected " +
                    std::to_string(expected_size.width) + "x" + std::to_string(expected_size.height));
  }
  return depth;
}

}  // namespace timclr::depth
