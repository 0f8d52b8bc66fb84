#include "libdata/depth/depth_colour.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <string>

#include <opencv2/imgproc.hpp>

namespace timclr::depth {

cv::Mat colorize_depth(const cv::Mat& depth, float near_mm, float far_mm) {
  CV_Assert(depth.type() == CV_16UC1 && far_mm > near_mm);
  cv::Mat scaled, colour;
  const double gain = 255.0 / (far_mm - near_mm);
  depth.convertTo(scaled, CV_8U, gain, -near_mm * gain);  // saturates outside the range
  cv::applyColorMap(scaled, colour, cv::COLORMAP_TURBO);
  colour.setTo(cv::Scalar(0, 0, 0), depth == 0);
  return colour;
}

void draw_depth_legend(cv::Mat& image, cv::Point origin, float near_mm, float far_mm, const cv::Scalar& text_colour) {
  char near[32], far[32];
  std::snprintf(near, sizeof near, "depth %.1f m", near_mm / 1000.0);
  std::snprintf(far, sizeof far, "%.1f m", far_mm / 1000.0);
  const auto label = [&](const std::string& text, cv::Point at) {
    cv::putText(image, text, at + cv::Point(0, 15), cv::FONT_HERSHEY_SIMPLEX, 0.45, text_colour, 1, cv::LINE_AA);
  };
  label(near, origin);
  const int bar_x = origin.x + 100, bar_width = std::max(16, std::min(256, image.cols - bar_x - 260));
  cv::Mat ramp(1, bar_width, CV_16UC1);
  for (int i = 0; i < bar_width; ++i)
    ramp.at<std::uint16_t>(0, i) =
        static_cast<std::uint16_t>(near_mm + (far_mm - near_mm) * i / static_cast<float>(std::max(1, bar_width - 1)));
  cv::Mat bar;
  cv::resize(colorize_depth(ramp, near_mm, far_mm), bar, cv::Size(bar_width, 12), 0, 0, cv::INTER_NEAREST);
  if (bar_x >= 0 && bar_x + bar_width <= image.cols && origin.y + 17 <= image.rows)
    bar.copyTo(image(cv::Rect(bar_x, origin.y + 5, bar_width, 12)));
  label(std::string(far) + " (clipped outside; black = no reading)", cv::Point(bar_x + bar_width + 6, origin.y));
}

}  // namespace timclr::depth
