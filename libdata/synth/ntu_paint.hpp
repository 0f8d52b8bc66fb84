#pragma once
// Small helpers the people and rooms of `synth ntu` share (ntu_body.cpp, ntu_room.cpp): colours
// from a palette with a random gain, luminance shifts, and unit vectors.
#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/core.hpp>

#include "libdata/core/random.hpp"

namespace timclr::synth::paint {

// `v` scaled to length 1; `fallback` when it has none.
inline cv::Point3d unit_or(const cv::Point3d& v, const cv::Point3d& fallback) {
  const double n = std::sqrt(v.dot(v));
  return n > 1e-12 ? v * (1.0 / n) : fallback;
}

// `c` with `delta` added to every channel, within 0-255.
inline cv::Vec3f add_luminance(const cv::Vec3f& c, float delta) {
  return {std::clamp(c[0] + delta, 0.f, 255.f), std::clamp(c[1] + delta, 0.f, 255.f),
          std::clamp(c[2] + delta, 0.f, 255.f)};
}

// `c` times a gain drawn from [lo, hi), capped at 255.
inline cv::Vec3f random_gain(KeyedRandom& r, const cv::Vec3f& c, double lo, double hi) {
  const float g = static_cast<float>(r.uniform(lo, hi));
  return {std::min(255.f, c[0] * g), std::min(255.f, c[1] * g), std::min(255.f, c[2] * g)};
}

// A colour of `palette` (drawn first), then its gain from [lo, hi).
inline cv::Vec3f palette_pick(KeyedRandom& r, const std::vector<cv::Vec3f>& palette, double lo, double hi) {
  const cv::Vec3f& c = palette[static_cast<std::size_t>(r.modulo(palette.size()))];
  return random_gain(r, c, lo, hi);
}

}  // namespace timclr::synth::paint
