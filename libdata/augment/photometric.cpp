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

// Per-thread scratch images: the steps run on every view, and fresh 150 KB buffers cost page
// faults (glibc returns freed blocks of that size to the kernel) that rival the work itself.
struct Scratch {
  cv::Mat luma, luma3, other;
};
Scratch& scratch() {
  thread_local Scratch mats;
  return mats;
}

// Makes `result` the image and keeps the old buffer as scratch for the next step, unless some
// other Mat still shares it (writing scratch would then change that Mat behind its back).
void adopt(cv::Mat& rgb, cv::Mat& result) {
  std::swap(rgb, result);
  if (result.u != nullptr && result.u->refcount > 1) result.release();
}

}  // namespace

void adjust_brightness(cv::Mat& rgb, double factor) { cv::LUT(rgb, blend_table(factor, 0.0), rgb); }

void adjust_contrast(cv::Mat& rgb, double factor) {
  cv::Mat& luma = scratch().luma;
  cv::cvtColor(rgb, luma, cv::COLOR_RGB2GRAY);
  const double mean = std::floor(cv::mean(luma)[0] + 0.5);  // PIL: int(mean + 0.5)
  cv::LUT(rgb, blend_table(factor, mean), rgb);
}

void adjust_saturation(cv::Mat& rgb, double factor) {
  Scratch& s = scratch();
  cv::cvtColor(rgb, s.luma, cv::COLOR_RGB2GRAY);
  cv::cvtColor(s.luma, s.luma3, cv::COLOR_GRAY2RGB);
  // Not in place: OpenCV's in-place addWeighted takes a path ~10x slower.
  cv::addWeighted(rgb, factor, s.luma3, 1.0 - factor, 0.0, s.other);
  adopt(rgb, s.other);
}

void adjust_hue(cv::Mat& rgb, double shift) {
  const int delta = static_cast<int>(shift * 255.0);  // PIL path: np.uint8 wrap of int(hue * 255)
  if (delta == 0) return;
  cv::Mat& hsv = scratch().other;
  cv::cvtColor(rgb, hsv, cv::COLOR_RGB2HSV_FULL);  // H scaled to [0, 256) like PIL's HSV mode
  // Wrapping uint8 addition on the H bytes only; cheaper than a 3-channel cv::LUT.
  const auto step = static_cast<std::uint8_t>(delta & 0xFF);
  for (int y = 0; y < hsv.rows; ++y) {
    std::uint8_t* p = hsv.ptr<std::uint8_t>(y);
    for (int x = 0; x < hsv.cols; ++x) p[3 * x] = static_cast<std::uint8_t>(p[3 * x] + step);
  }
  cv::cvtColor(hsv, rgb, cv::COLOR_HSV2RGB_FULL);
}

void to_grayscale(cv::Mat& rgb) {
  cv::Mat& luma = scratch().luma;
  cv::cvtColor(rgb, luma, cv::COLOR_RGB2GRAY);
  cv::cvtColor(luma, rgb, cv::COLOR_GRAY2RGB);
}

int blur_kernel_size(double sigma) { return 2 * static_cast<int>(std::ceil(3.0 * sigma)) + 1; }

void gaussian_blur(cv::Mat& rgb, double sigma) {
  // sepFilter2D with a float kernel is ~2x faster here than GaussianBlur's bit-exact 8-bit path.
  const cv::Mat kernel = cv::getGaussianKernel(blur_kernel_size(sigma), sigma, CV_32F);
  Scratch& s = scratch();
  cv::sepFilter2D(rgb, s.other, -1, kernel, kernel, cv::Point(-1, -1), 0, cv::BORDER_REFLECT_101);
  adopt(rgb, s.other);
}

void solarize(cv::Mat& rgb, int threshold) {
  cv::Mat table(1, 256, CV_8U);
  for (int v = 0; v < 256; ++v) table.at<std::uint8_t>(v) = static_cast<std::uint8_t>(v >= threshold ? 255 - v : v);
  cv::LUT(rgb, table, rgb);
}

}  // namespace timclr::augment
