#include "libdata/augment/view_params.hpp"

#include <algorithm>
#include <cmath>

#include "libdata/core/error.hpp"

namespace timclr::augment {

namespace {

// Python's round(): to nearest, ties to even (std::nearbyint under the default rounding mode).
int round_half_even(double x) { return static_cast<int>(std::nearbyint(x)); }

// torch.randperm(4), as a Fisher-Yates shuffle of the four steps.
std::array<JitterStep, 4> draw_jitter_order(CounterRng& rng) {
  std::array<JitterStep, 4> order = {JitterStep::brightness, JitterStep::contrast, JitterStep::saturation,
                                     JitterStep::hue};
  for (std::size_t i = order.size() - 1; i > 0; --i) std::swap(order[i], order[rng.scaled(i + 1)]);
  return order;
}

void draw_jitter(const AugmentConfig& config, CounterRng& rng, ViewParams& params) {
  params.jitter = rng.bernoulli(config.jitter_p);
  if (!params.jitter) return;
  params.jitter_order = draw_jitter_order(rng);
  // ColorJitter._check_input: a strength s means a factor in [max(0, 1 - s), 1 + s].
  params.brightness = rng.uniform(std::max(0.0, 1.0 - config.brightness), 1.0 + config.brightness);
  params.contrast = rng.uniform(std::max(0.0, 1.0 - config.contrast), 1.0 + config.contrast);
  params.saturation = rng.uniform(std::max(0.0, 1.0 - config.saturation), 1.0 + config.saturation);
  params.hue = rng.uniform(-config.hue, config.hue);
}

}  // namespace

AugmentConfig AugmentConfig::for_mode(pairs::PairMode mode) {
  AugmentConfig config;
  config.augment = mode != pairs::PairMode::kNaturalOnly;
  return config;
}

AugmentConfig AugmentConfig::for_mode(const std::string& mode) { return for_mode(pairs::parse_pair_mode(mode)); }

cv::Rect draw_resized_crop(CounterRng& rng, cv::Size source, double crop_min, double crop_max, double ratio_min,
                           double ratio_max) {
  const int width = source.width, height = source.height;
  const double area = static_cast<double>(width) * height;
  const double log_lo = std::log(ratio_min), log_hi = std::log(ratio_max);
  for (int attempt = 0; attempt < 10; ++attempt) {
    const double target_area = area * rng.uniform(crop_min, crop_max);
    const double aspect = std::exp(rng.uniform(log_lo, log_hi));
    const int w = round_half_even(std::sqrt(target_area * aspect));
    const int h = round_half_even(std::sqrt(target_area / aspect));
    if (0 < w && w <= width && 0 < h && h <= height) {
      const int y = static_cast<int>(rng.scaled(static_cast<std::uint64_t>(height - h + 1)));
      const int x = static_cast<int>(rng.scaled(static_cast<std::uint64_t>(width - w + 1)));
      return {x, y, w, h};
    }
  }
  const double in_ratio = static_cast<double>(width) / height;
  int w = width, h = height;
  if (in_ratio < ratio_min) {
    h = round_half_even(w / ratio_min);
  } else if (in_ratio > ratio_max) {
    w = round_half_even(h * ratio_max);
  }
  return {(width - w) / 2, (height - h) / 2, w, h};
}

const std::vector<Setting<AugmentConfig>>& AugmentConfig::settings() {
  static const std::vector<Setting<AugmentConfig>> rows = {
      setting("size", &AugmentConfig::size, "side of the square views (at most the cache's frame height)",
              between(32, 4096)),
      setting("crop-min", &AugmentConfig::crop_min,
              "smallest RandomResizedCrop area fraction (moco-v3's ResNet runs; 0.08 is its ViT default, which "
              "leaves 9-10 % of depth views without a person pixel)",
              between(0, 1, true)),
  };
  return rows;
}

ViewParams natural_view_params(cv::Size source) {
  const int side = std::min(source.width, source.height);
  ViewParams params;
  params.crop = {(source.width - side) / 2, (source.height - side) / 2, side, side};
  return params;
}

ViewParams draw_view_params(const AugmentConfig& config, const StreamKey& key, cv::Size source) {
  if (source.width <= 0 || source.height <= 0) fail("cannot draw a view of an empty image");
  if (!config.augment) return natural_view_params(source);
  const std::size_t view = key.view == 0 ? 0 : 1;
  CounterRng rng(key);
  ViewParams params;
  // The steps in moco-v3's order; the flip comes last there but commutes with every
  // photometric step, so where it is applied does not matter.
  params.crop = draw_resized_crop(rng, source, config.crop_min, config.crop_max, config.ratio_min, config.ratio_max);
  draw_jitter(config, rng, params);
  params.gray = rng.bernoulli(config.gray_p);
  params.blur = rng.bernoulli(config.blur_p[view]);
  if (params.blur) {
    params.blur_sigma = rng.uniform(config.blur_sigma_min, config.blur_sigma_max);
    if (config.blur_reference_size > 0)
      params.blur_sigma *= static_cast<double>(config.size) / static_cast<double>(config.blur_reference_size);
  }
  params.solarize = rng.bernoulli(config.solarize_p[view]);
  params.flip = rng.bernoulli(config.flip_p);
  return params;
}

}  // namespace timclr::augment
