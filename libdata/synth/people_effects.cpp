#include "libdata/synth/people_effects.hpp"

#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "libdata/core/random.hpp"

namespace timclr::synth {

void apply_light(cv::Mat& rgb, const LightEffect& l, std::uint64_t key) {
  if (l.condition == "normal") return;
  cv::Vec3d gains(l.gain, l.gain, l.gain);
  const double s = l.cast_strength;
  if (l.cast == "warm") gains = {1 + s, 1, 1 - s};
  if (l.cast == "cool") gains = {1 - s, 1, 1 + s};
  if (l.cast == "green") gains = {1 - s / 2, 1 + s, 1 - s / 2};
  if (l.cast == "magenta") gains = {1 + s, 1 - s, 1 + s};
  cv::Mat f;
  rgb.convertTo(f, CV_32FC3);
  cv::multiply(f, cv::Scalar(gains[0], gains[1], gains[2]), f);
  if (l.noise_sigma > 0) {
    cv::Mat noise(f.size(), CV_32FC3);
    cv::RNG rng(key);
    rng.fill(noise, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(l.noise_sigma));
    f += noise;
  }
  f.convertTo(rgb, CV_8UC3);  // rounds and saturates
}

std::string DepthDefects::summary() const {
  std::string s;
  for (auto [on, name] : {std::pair{flying, "flying"}, {holes, "holes"}, {quantise, "quantised"}, {range, "range"}})
    if (on) s += (s.empty() ? "" : "+") + std::string(name);
  return s.empty() ? "none" : s;
}

namespace {

// std::round for 0 <= x < 2^31, without the library call (the conversion and the difference are
// exact there, so the result is the same double).
double round_non_negative(double x) {
  const auto r = static_cast<double>(static_cast<std::int64_t>(x));
  return x - r >= 0.5 ? r + 1 : r;
}

}  // namespace

std::uint16_t quantise_depth(std::uint16_t z) {
  if (z == 0) return 0;
  const double step = 1 + 1.25e-6 * z * static_cast<double>(z);
  return static_cast<std::uint16_t>(std::min(65535.0, round_non_negative(round_non_negative(z / step) * step)));
}

void apply_depth_defects(cv::Mat& depth, DepthDefects& d, std::uint64_t key) {
  KeyedRandom r(key);
  const double total = static_cast<double>(depth.total());
  if (d.flying) {
    const cv::Mat before = depth.clone();
    std::int64_t changed = 0;
    for (int y = 0; y < depth.rows; ++y) {
      const auto* in = before.ptr<std::uint16_t>(y);
      auto* out = depth.ptr<std::uint16_t>(y);
      for (int x = 1; x + 1 < depth.cols; ++x) {
        const int a = in[x - 1], b = in[x + 1];
        if (std::abs(a - b) <= 250 || a == 0 || b == 0 || r.uniform() < 0.5) continue;
        out[x] = static_cast<std::uint16_t>(std::lround(a + (b - a) * r.uniform(0.2, 0.8)));
        ++changed;
      }
    }
    d.flying_fraction = changed / total;
  }
  if (d.quantise) {
    // quantise_depth of every 16-bit value, computed once (the frames take it per pixel).
    static const std::vector<std::uint16_t> quantised = [] {
      std::vector<std::uint16_t> table(65536);
      for (std::size_t z = 0; z < table.size(); ++z) table[z] = quantise_depth(static_cast<std::uint16_t>(z));
      return table;
    }();
    for (int y = 0; y < depth.rows; ++y) {
      auto* row = depth.ptr<std::uint16_t>(y);
      for (int x = 0; x < depth.cols; ++x) row[x] = quantised[row[x]];
    }
  }
  if (d.range) {
    const auto far = static_cast<std::uint16_t>(std::lround(d.range_max_m * 1000));
    cv::Mat out = (depth > far) | ((depth < 500) & (depth > 0));
    d.out_of_range_fraction = cv::countNonZero(out) / total;
    depth.setTo(0, out);
  }
  if (d.holes) {
    const int before = cv::countNonZero(depth == 0);
    const int n = 3 + static_cast<int>(r.modulo(8));
    for (int k = 0; k < n; ++k) {
      const cv::Point c(static_cast<int>(r.modulo(static_cast<std::uint64_t>(depth.cols))),
                        static_cast<int>(r.modulo(static_cast<std::uint64_t>(depth.rows))));
      const cv::Size axes(static_cast<int>(depth.cols * r.uniform(0.01, 0.05)),
                          static_cast<int>(depth.rows * r.uniform(0.01, 0.06)));
      cv::ellipse(depth, c, axes, r.uniform(0, 180), 0, 360, cv::Scalar(0), cv::FILLED);
    }
    d.hole_fraction = (cv::countNonZero(depth == 0) - before) / total;
  }
}

}  // namespace timclr::synth
