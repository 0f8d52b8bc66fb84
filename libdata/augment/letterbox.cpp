#include "libdata/augment/letterbox.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace timclr::augment {

Letterbox letterbox_for(cv::Size source, int size) {
  Letterbox l;
  l.scale = std::min(static_cast<double>(size) / source.width, static_cast<double>(size) / source.height);
  l.pad_x = std::floor((size - std::round(source.width * l.scale)) / 2);
  l.pad_y = std::floor((size - std::round(source.height * l.scale)) / 2);
  return l;
}

cv::Mat letterbox_image(const cv::Mat& source, int size, int interpolation, const cv::Scalar& fill) {
  const Letterbox l = letterbox_for(source.size(), size);
  const cv::Size scaled(static_cast<int>(std::round(source.cols * l.scale)),
                        static_cast<int>(std::round(source.rows * l.scale)));
  cv::Mat resized;
  cv::resize(source, resized, scaled, 0, 0, interpolation);
  cv::Mat out(size, size, source.type(), fill);
  resized.copyTo(out(cv::Rect(static_cast<int>(l.pad_x), static_cast<int>(l.pad_y), scaled.width, scaled.height)));
  return out;
}

}  // namespace timclr::augment
