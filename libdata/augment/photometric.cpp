#include "libdata/augment/photometric.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace timclr::augment {

namespace {

// 256-entry table for a blend `base + factor * (v - base)` truncated and clamped like PIL.
cv::Mat blend_table(double factor, double base) {
  cv::Mat table(1, 256, CV_8U);
  for (int v = 0; v < 256; ++v) {
    const auto blended = static_cast<float>(base + factor * (v - base));
    table.at<std::uint8_t>(v) = static_cast<std::uint8_t>(std::clamp(blended, 0.0f, 255.0f));
  }
  return table;
}

}  // namespace

void adjust_brightness(cv::Mat& rgb, double factor) { cv::LUT(rgb, blend_table(factor, 0.0), rgb); }

void adjust_contrast(cv::Mat& rgb, double factor) {
  cv::Mat luma;
  cv::cvtColor(rgb, luma, cv::COLOR_RGB2GRAY);
  const double mean = std::floor(cv::mean(luma)[0] + 0.5);  // PIL: int(mean + 0.5)
  cv::LUT(rgb, blend_table(factor, mean), rgb);
}

void adjust_saturation(cv::Mat& rgb, double factor) {
  cv::Mat luma, luma3;
  cv::cvtColor(rgb, luma, cv::COLOR_RGB2GRAY);
  cv::cvtColor(luma, luma3, cv::COLOR_GRAY2RGB);
  cv::addWeighted(rgb, factor, luma3, 1.0 - factor, 0.0, rgb);
}

void adjust_hue(cv::Mat& rgb, double shift) {
  const int delta = static_cast<int>(shift * 255.0);  // PIL path: np.uint8 wrap of int(hue * 255)
  if (delta == 0) return;
  cv::Mat hsv;
  cv::cvtColor(rgb, hsv, cv::COLOR_RGB2HSV_FULL);  // H scaled to [0, 256) like PIL's HSV mode
  cv::Mat table(1, 256, CV_8UC3);
  for (int v = 0; v < 256; ++v) {
    table.at<cv::Vec3b>(v) = cv::Vec3b(static_cast<std::uint8_t>((v + delta) & 0xFF), static_cast<std::uint8_t>(v),
                                       static_cast<std::uint8_t>(v));
  }
  cv::LUT(hsv, table, hsv);
  cv::cvtColor(hsv, rgb, cv::COLOR_HSV2RGB_FULL);
}

void to_grayscale(cv::Mat& rgb) {
  cv::Mat luma;
  cv::cvtColor(rgb, luma, cv::COLOR_RGB2GRAY);
  cv::cvtColor(luma, rgb, cv::COLOR_GRAY2RGB);
}

int blur_kernel_size(double sigma) { return 2 * static_cast<int>(std::ceil(3.0 * sigma)) + 1; }

void gaussian_blur(cv::Mat& rgb, double sigma) {
  const int side = blur_kernel_size(sigma);
  cv::GaussianBlur(rgb, rgb, cv::Size(side, side), sigma, sigma, cv::BORDER_REFLECT_101);
}

void solarize(cv::Mat& rgb, int threshold) {
  cv::Mat table(1, 256, CV_8U);
  for (int v = 0; v < 256; ++v) table.at<std::uint8_t>(v) = static_cast<std::uint8_t>(v >= threshold ? 255 - v : v);
  cv::LUT(rgb, table, rgb);
}

}  // namespace timclr::augment
