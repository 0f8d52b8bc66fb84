#include "libdata/augment/view_transform.hpp"

#include <algorithm>
#include <array>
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
  check_frame(rgb, depth, params.crop);
  const cv::Size out_size(config.size, config.size);
  View view;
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
  return view;
}

void normalize_rgb(const cv::Mat& rgb, float* out) {
  CV_Assert(rgb.type() == CV_8UC3);
  // One table per channel turns the affine map into a load: 3 x 256 floats stay in L1.
  static const auto table = [] {
    std::array<std::array<float, 256>, 3> t;
    for (int c = 0; c < 3; ++c) {
      for (int v = 0; v < 256; ++v) t[c][v] = (static_cast<float>(v) / 255.0f - kImagenetMean[c]) / kImagenetStd[c];
    }
    return t;
  }();
  const int width = rgb.cols;
  const std::size_t plane = rgb.total();
  float* r = out;
  float* g = out + plane;
  float* b = out + 2 * plane;
  for (int y = 0; y < rgb.rows; ++y) {
    const std::uint8_t* row = rgb.ptr<std::uint8_t>(y);
    for (int x = 0; x < width; ++x) {
      *r++ = table[0][row[3 * x]];
      *g++ = table[1][row[3 * x + 1]];
      *b++ = table[2][row[3 * x + 2]];
    }
  }
}

void normalize_depth(const cv::Mat& depth, float* out) {
  CV_Assert(depth.type() == CV_16UC1);
  constexpr float inverse = 1.0f / kDepthScaleMm;
  for (int y = 0; y < depth.rows; ++y) {
    const std::uint16_t* row = depth.ptr<std::uint16_t>(y);
    for (int x = 0; x < depth.cols; ++x) *out++ = std::min(static_cast<float>(row[x]) * inverse, 1.0f);
  }
}

}  // namespace timclr::augment
