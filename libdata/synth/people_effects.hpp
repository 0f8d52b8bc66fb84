#pragma once
// Image-level factors of the people set, applied after rendering: light on the RGB image only
// (a depth sensor does not see it) and sensor defects on the depth image only. Each returns the
// amounts it applied, as recorded in the dataset.
#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

namespace timclr::synth {

struct LightEffect {
  std::string condition = "normal";  // normal low over cast
  double gain = 1;                   // low, over: out = in * gain (+ noise); cast: 1
  double noise_sigma = 0;            // low: Gaussian sensor noise, 8-bit levels, per channel
  std::string cast = "none";         // cast: warm cool green magenta
  double cast_strength = 0;          // channel gains 1 +/- strength
};

// out = saturate(round(in * gain * channel_gain + N(0, noise_sigma))), noise from `key`.
void apply_light(cv::Mat& rgb, const LightEffect& light, std::uint64_t key);

struct DepthDefects {
  bool holes = false, flying = false, range = false, quantise = false;
  double range_max_m = 0;  // range: readings beyond (and nearer than 0.5 m) become 0
  // Measured while applying: fractions of all pixels.
  double hole_fraction = 0, flying_fraction = 0, out_of_range_fraction = 0;
  std::string summary() const;  // "flying+holes+quantised+range" (set ones) or "none"
};

// Kinect-v2-like quantisation: depth z (mm) is rounded to steps of 1 + 1.25e-6 z^2 mm (about
// 2 mm at 1 m, 21 mm at 4 m).
std::uint16_t quantise_depth(std::uint16_t z_mm);

// Applies the set defects: flying pixels (half of the pixels beside a depth edge > 250 mm get a
// value between the two sides), quantisation, range limits, holes (elliptic patches of 0).
void apply_depth_defects(cv::Mat& depth, DepthDefects& defects, std::uint64_t key);

}  // namespace timclr::synth
