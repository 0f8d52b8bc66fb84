#include "libdata/augment/view_transform.hpp"

#include <algorithm>
#include <string>

#include <opencv2/imgproc.hpp>

#include "libdata/augment/photometric.hpp"
#include "libdata/core/error.hpp"

namespace timclr::augment {

namespace {

void check_frame(const cv::Mat& rgb, const cv::Mat& depth, const cv::Rect& crop) {
  if (rgb.type() != CV_8UC3)
    fail("view: RGB frame must be 8-bit, 3 channels (got type " + std::to_string(rgb.type()) + ")");
  if (depth.type() != CV_16UC1)
    fail("view: depth frame must be 16-bit, 1 channel (got type " + std::to_string(depth.type()) + ")");
  if (rgb.size() != depth.size()) {
    fail("view: RGB is " + std::to_string(rgb.cols) + "x" + std::to_string(rgb.rows) + " but depth is " +
         std::to_string(depth.cols) + "x" + std::to_string(depth.rows) +
         "; depth must be registered onto the RGB grid");
  }
  if ((crop & cv::Rect(0, 0, rgb.cols, rgb.rows)) != crop || crop.empty()) {
    fail("view: crop box " + std::to_string(crop.width) + "x" + std::to_string(crop.height) + "+" +
         std::to_string(crop.x) + "+" + std::to_string(crop.y) + " is not inside the " + std::to_string(rgb.cols) +
         "x" + std::to_string(rgb.rows) + " frame");
  }
}

void apply_jitter(const ViewParams& params, cv::Mat& rgb) {
  for (const JitterStep step : params.jitter_order) {
    switch (step) {
      case JitterStep::brightness:
        adjust_brightness(rgb, params.brightness);
        break;
      case JitterStep::contrast:
        adjust_contrast(rgb, params.contrast);
        break;
      case JitterStep::saturation:
        adjust_saturation(rgb, params.saturation);
        break;
      case JitterStep::hue:
        adjust_hue(rgb, params.hue);
        break;
    }
  }
}

}  // namespace

View apply_view(const ViewParams& params, const AugmentConfig& config, const cv::Mat& rgb, const cv::Mat& depth) {
  View view;
  apply_view_into(params, config, rgb, depth, view);
  return view;
}

void apply_view_into(const ViewParams& params, const AugmentConfig& config, const cv::Mat& rgb, const cv::Mat& depth,
                     View& view) {
  check_frame(rgb, depth, params.crop);
  const cv::Size out_size(config.size, config.size);
  cv::resize(rgb(params.crop), view.rgb, out_size, 0, 0, cv::INTER_LINEAR);
  cv::resize(depth(params.crop), view.depth, out_size, 0, 0, cv::INTER_NEAREST_EXACT);
  if (params.flip) {
    cv::flip(view.rgb, view.rgb, 1);
    cv::flip(view.depth, view.depth, 1);
  }
  if (params.jitter) apply_jitter(params, view.rgb);
  if (params.gray) to_grayscale(view.rgb);
  if (params.blur) gaussian_blur(view.rgb, params.blur_sigma);
  if (params.solarize) solarize(view.rgb, config.solarize_threshold);
}

void normalize_rgb(const cv::Mat& rgb, float* out, const float* mean, const float* std) {
  CV_Assert(rgb.type() == CV_8UC3);
  // Split to 8-bit planes, then one SIMD convertTo per plane straight into the output: about
  // twice as fast as a per-pixel table loop writing three planes at once.
  thread_local cv::Mat planes[3];
  cv::split(rgb, planes);
  const std::size_t plane = rgb.total();
  for (int c = 0; c < 3; ++c) {
    cv::Mat target(rgb.rows, rgb.cols, CV_32F, out + c * plane);
    const double alpha = 1.0 / (255.0 * std[c]);
    planes[c].convertTo(target, CV_32F, alpha, -static_cast<double>(mean[c]) / std[c]);
  }
}

void normalize_depth(const cv::Mat& depth, float* out, float scale_mm) {
  CV_Assert(depth.type() == CV_16UC1);
  cv::Mat target(depth.rows, depth.cols, CV_32F, out);
  depth.convertTo(target, CV_32F, 1.0 / scale_mm);
  cv::min(target, 1.0, target);
}

}  // namespace timclr::augment
