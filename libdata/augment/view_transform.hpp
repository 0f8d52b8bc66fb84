#pragma once
// Applying drawn ViewParams to one RGB-D frame, and turning the result into network input.
#include <opencv2/core.hpp>

#include "libdata/augment/view_params.hpp"

namespace timclr::augment {

// One augmented view, S x S: rgb CV_8UC3 (RGB order), depth CV_16UC1 (millimetres, 0 = none).
struct View {
  cv::Mat rgb;
  cv::Mat depth;
};

// The geometric part on both images (the same crop box and flip), then the photometric part
// (jitter in params.jitter_order, grayscale, blur, solarize) on RGB only. RGB is resized bilinear
// (cv::INTER_LINEAR, half-pixel centres like PIL and torchvision; no antialiasing, which only
// matters for crops more than ~2x larger than S); depth nearest-neighbour (cv::INTER_NEAREST_EXACT,
// so every output depth is an input depth and 0 stays 0). Only the crop is resized.
// DataError when rgb is not CV_8UC3, depth not CV_16UC1, their sizes differ, or the crop is not
// inside them.
View apply_view(const ViewParams& params, const AugmentConfig& config, const cv::Mat& rgb, const cv::Mat& depth);
// The same into `out`, reusing its buffers when they already have the output size (a worker that
// keeps one View per thread allocates nothing per view).
void apply_view_into(const ViewParams& params, const AugmentConfig& config, const cv::Mat& rgb, const cv::Mat& depth,
                     View& out);

// Depth normalisation: millimetres / kDepthScaleMm clipped to [0, 1], so 10 m maps to 1 (Kinect
// v2 reads up to ~8 m) and "no reading" (0) stays 0.
inline constexpr float kDepthScaleMm = 10000.0f;

// ImageNet statistics torchvision's Normalize uses, in RGB order, on values scaled to [0, 1].
inline constexpr float kImagenetMean[3] = {0.485f, 0.456f, 0.406f};
inline constexpr float kImagenetStd[3] = {0.229f, 0.224f, 0.225f};

// Writes `rgb` (CV_8UC3, RGB) as CHW float32 ((v / 255 - mean) / std) into out[3 * H * W];
// ImageNet's mean and std unless given (the detector's batches give their own).
void normalize_rgb(const cv::Mat& rgb, float* out, const float* mean = kImagenetMean, const float* std = kImagenetStd);
// Writes `depth` (CV_16UC1, mm) as 1HW float32 (min(mm / kDepthScaleMm, 1)) into out[H * W].
void normalize_depth(const cv::Mat& depth, float* out, float scale_mm = kDepthScaleMm);

}  // namespace timclr::augment
