#pragma once
// The random part of a MoCo v3 view (docs/method.md, augmentation table): which crop, flip, jitter,
// grayscale, blur and solarize one view gets. Drawing is separate from applying so that tests can
// check the statistics of the draws and a caller can re-apply a recorded view exactly.
#include <array>
#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "libdata/augment/counter_rng.hpp"
#include "libdata/core/options.hpp"
#include "libdata/pairs/plan_options.hpp"

namespace timclr::augment {

// The recipe. Defaults are MoCo v3's (moco-v3 main_moco.py, augmentation1 / augmentation2);
// index [0] is view 1 and [1] is view 2 where the two views differ.
struct AugmentConfig {
  int size = 224;       // output side S (square views)
  bool augment = true;  // false: natural-only, the centre square resized to S
  // RandomResizedCrop area fraction: 0.2, moco-v3's ResNet runs (its ViT default, 0.08, leaves
  // 9-10 % of depth views without a person pixel: benchmarks/bench_depth_views.cpp).
  double crop_min = 0.2;
  double crop_max = 1.0;
  double ratio_min = 3.0 / 4.0;  // RandomResizedCrop aspect ratio w / h
  double ratio_max = 4.0 / 3.0;
  double flip_p = 0.5;    // horizontal flip, shared by RGB and depth
  double jitter_p = 0.8;  // ColorJitter applied
  double brightness = 0.4, contrast = 0.4, saturation = 0.2, hue = 0.1;
  double gray_p = 0.2;  // RandomGrayscale
  std::array<double, 2> blur_p = {1.0, 0.1};
  double blur_sigma_min = 0.1, blur_sigma_max = 2.0;
  // The sigma range is MoCo v3's for 224-px views: a drawn sigma is scaled by size / this side,
  // so a view of any size is blurred as much relative to its size (0: no scaling).
  int blur_reference_size = 224;
  std::array<double, 2> solarize_p = {0.0, 0.2};
  int solarize_threshold = 128;  // pixels >= threshold are inverted

  // The config for a pair mode: combined and augment-only augment, natural-only does not (the
  // two modes that augment differ only in the pair plan, t2 = t1).
  static AugmentConfig for_mode(pairs::PairMode mode);
  // The same for a mode's name (pairs::parse_pair_mode: DataError on other names).
  static AugmentConfig for_mode(const std::string& mode);
  // What a user sets (--size, --crop-min), declared here for every tool that draws views
  // (pretrain, shards preview); the rest is the fixed recipe.
  static const std::vector<Setting<AugmentConfig>>& settings();
};

// ColorJitter's four steps; torchvision applies them in a random order drawn per image.
enum class JitterStep : std::uint8_t { brightness, contrast, saturation, hue };

struct ViewParams {
  cv::Rect crop;  // in source pixels, always inside the source image
  bool flip = false;
  bool jitter = false;  // when false the factors below are the identity
  std::array<JitterStep, 4> jitter_order = {JitterStep::brightness, JitterStep::contrast, JitterStep::saturation,
                                            JitterStep::hue};
  double brightness = 1.0, contrast = 1.0, saturation = 1.0;  // blend factors, 1 = unchanged
  double hue = 0.0;                                           // hue shift in turns, [-0.5, 0.5]
  bool gray = false;
  bool blur = false;
  double blur_sigma = 0.0;  // in output pixels (scaled to the view's size); 0 when blur is false
  bool solarize = false;
};

// torchvision's RandomResizedCrop.get_params: up to 10 tries of (area fraction ~ U(scale),
// log aspect ~ U(log ratio)), sides rounded half-to-even like Python's round(), accepted when the
// box fits; else the centre crop clamped to the ratio range. `source` must be non-empty.
cv::Rect draw_resized_crop(CounterRng& rng, cv::Size source, double crop_min, double crop_max, double ratio_min,
                           double ratio_max);

// All draws of view `key.view` (0 or 1) of a pair whose frames are `source` pixels. Pure function
// of (config, key, source): the same arguments give the same params on any thread.
ViewParams draw_view_params(const AugmentConfig& config, const StreamKey& key, cv::Size source);

// The params of a natural-only view: the centre square (side = the shorter side), nothing else.
ViewParams natural_view_params(cv::Size source);

}  // namespace timclr::augment
