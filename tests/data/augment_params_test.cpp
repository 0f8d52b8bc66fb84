// The draws of the MoCo v3 recipe obey docs/method.md's augmentation table: bounds hold for every draw,
// and the rates of the random steps match their probabilities within binomial tolerances.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include "libdata/augment/view_params.hpp"
#include "libdata/core/error.hpp"

namespace timclr::augment {
namespace {

const cv::Size kSource(455, 256);
constexpr int kDraws = 4000;

std::vector<ViewParams> draw_many(const AugmentConfig& config, std::uint64_t view, cv::Size source = kSource) {
  std::vector<ViewParams> draws;
  for (int pair = 0; pair < kDraws; ++pair) {
    draws.push_back(draw_view_params(config, {7, 3, static_cast<std::uint64_t>(pair), view}, source));
  }
  return draws;
}

// The fraction of draws with `flag` lies within 4.5 binomial standard deviations of p (a false
// alarm about once in 150,000 runs); p = 0 or 1 must hold exactly.
template <class Flag>
void expect_rate(const std::vector<ViewParams>& draws, double p, Flag flag) {
  double hits = 0;
  for (const auto& params : draws) hits += flag(params) ? 1 : 0;
  const double n = static_cast<double>(draws.size());
  const double tolerance = 4.5 * std::sqrt(p * (1 - p) / n);
  EXPECT_NEAR(hits / n, p, tolerance) << hits << " of " << n;
}

TEST(AugmentParams, CropAreaFractionStaysWithinScaleRange) {
  for (const double crop_min : {0.08, 0.2}) {
    AugmentConfig config;
    config.crop_min = crop_min;
    double smallest = 1, largest = 0;
    for (const auto& params : draw_many(config, 0)) {
      const double area = static_cast<double>(kSource.area());
      // Sides are rounded to whole pixels, so allow half a pixel on each side.
      EXPECT_GE((params.crop.width + 0.5) * (params.crop.height + 0.5), crop_min * area);
      EXPECT_LE((params.crop.width - 0.5) * (params.crop.height - 0.5), area);
      const double fraction = params.crop.area() / area;
      smallest = std::min(smallest, fraction);
      largest = std::max(largest, fraction);
    }
    EXPECT_LT(smallest, crop_min + 0.02);  // the whole range is reached
    EXPECT_GT(largest, 0.7);
  }
}

TEST(AugmentParams, CropAspectRatioStaysWithinRatioRange) {
  double lowest = 10, highest = 0;
  for (const auto& params : draw_many(AugmentConfig{}, 1)) {
    const double w = params.crop.width, h = params.crop.height;
    EXPECT_GE(std::log((w + 0.5) / (h - 0.5)), std::log(3.0 / 4.0));
    EXPECT_LE(std::log((w - 0.5) / (h + 0.5)), std::log(4.0 / 3.0));
    lowest = std::min(lowest, w / h);
    highest = std::max(highest, w / h);
  }
  EXPECT_LT(lowest, 0.77);
  EXPECT_GT(highest, 1.30);
}

TEST(AugmentParams, CropBoxLiesInsideTheSource) {
  const cv::Rect frame(0, 0, kSource.width, kSource.height);
  for (const auto& params : draw_many(AugmentConfig{}, 0)) EXPECT_EQ(params.crop & frame, params.crop);
}

TEST(AugmentParams, CropFallsBackToRatioClampedCentreWhenNoTryFits) {
  // A 1000 x 10 strip: no box of >= 99 % of the area with ratio <= 4/3 fits, so all ten tries fail.
  CounterRng rng({1, 0, 0, 0});
  const cv::Rect crop = draw_resized_crop(rng, cv::Size(1000, 10), 0.99, 1.0, 3.0 / 4.0, 4.0 / 3.0);
  EXPECT_EQ(crop, cv::Rect(493, 0, 13, 10));  // w = round(10 * 4/3), centred
}

TEST(AugmentParams, FlipRateIsOneHalf) {
  expect_rate(draw_many(AugmentConfig{}, 0), 0.5, [](const ViewParams& p) { return p.flip; });
}

TEST(AugmentParams, JitterRateIsPointEight) {
  for (std::uint64_t view : {0, 1}) {
    expect_rate(draw_many(AugmentConfig{}, view), 0.8, [](const ViewParams& p) { return p.jitter; });
  }
}

TEST(AugmentParams, JitterFactorsStayWithinStrengths) {
  for (const auto& params : draw_many(AugmentConfig{}, 0)) {
    if (!params.jitter) continue;
    EXPECT_GE(params.brightness, 0.6);
    EXPECT_LE(params.brightness, 1.4);
    EXPECT_GE(params.contrast, 0.6);
    EXPECT_LE(params.contrast, 1.4);
    EXPECT_GE(params.saturation, 0.8);
    EXPECT_LE(params.saturation, 1.2);
    EXPECT_GE(params.hue, -0.1);
    EXPECT_LE(params.hue, 0.1);
  }
}

TEST(AugmentParams, JitterOrderTakesAllTwentyFourPermutations) {
  std::set<std::array<JitterStep, 4>> orders;
  for (const auto& params : draw_many(AugmentConfig{}, 0)) {
    if (!params.jitter) continue;
    std::set<JitterStep> steps(params.jitter_order.begin(), params.jitter_order.end());
    EXPECT_EQ(steps.size(), 4u);
    orders.insert(params.jitter_order);
  }
  EXPECT_EQ(orders.size(), 24u);
}

TEST(AugmentParams, GrayscaleRateIsPointTwo) {
  expect_rate(draw_many(AugmentConfig{}, 1), 0.2, [](const ViewParams& p) { return p.gray; });
}

TEST(AugmentParams, BlurAlwaysOnViewOneAndOneInTenOnViewTwo) {
  expect_rate(draw_many(AugmentConfig{}, 0), 1.0, [](const ViewParams& p) { return p.blur; });
  expect_rate(draw_many(AugmentConfig{}, 1), 0.1, [](const ViewParams& p) { return p.blur; });
}

TEST(AugmentParams, BlurSigmaStaysWithinRange) {
  for (const auto& params : draw_many(AugmentConfig{}, 0)) {
    EXPECT_GE(params.blur_sigma, 0.1);
    EXPECT_LE(params.blur_sigma, 2.0);
  }
}

TEST(AugmentParams, BlurSigmaScalesWithTheViewSize) {
  // MoCo v3's U(0.1, 2.0) is for 224-px views: a 64-px view draws the same blur relative to its
  // size, sigma in [0.1, 2.0] x 64 / 224, from the same stream.
  AugmentConfig small;
  small.size = 64;
  const auto at224 = draw_many(AugmentConfig{}, 0), at64 = draw_many(small, 0);
  ASSERT_EQ(at224.size(), at64.size());
  double top = 0;
  for (std::size_t i = 0; i < at64.size(); ++i) {
    EXPECT_NEAR(at64[i].blur_sigma, at224[i].blur_sigma * 64.0 / 224.0, 1e-12);
    top = std::max(top, at64[i].blur_sigma);
  }
  EXPECT_LE(top, 2.0 * 64.0 / 224.0 + 1e-12);
  EXPECT_GT(top, 0.5);  // the draws fill the scaled range
}

TEST(AugmentParams, SolarizeNeverOnViewOneAndOneInFiveOnViewTwo) {
  expect_rate(draw_many(AugmentConfig{}, 0), 0.0, [](const ViewParams& p) { return p.solarize; });
  expect_rate(draw_many(AugmentConfig{}, 1), 0.2, [](const ViewParams& p) { return p.solarize; });
}

TEST(AugmentParams, SameKeysGiveSameParams) {
  const StreamKey key{11, 4, 123, 1};
  const auto a = draw_view_params(AugmentConfig{}, key, kSource);
  const auto b = draw_view_params(AugmentConfig{}, key, kSource);
  EXPECT_EQ(a.crop, b.crop);
  EXPECT_EQ(a.flip, b.flip);
  EXPECT_EQ(a.brightness, b.brightness);
  EXPECT_EQ(a.hue, b.hue);
  EXPECT_EQ(a.jitter_order, b.jitter_order);
  EXPECT_EQ(a.blur_sigma, b.blur_sigma);
}

TEST(AugmentParams, EveryKeyWordChangesTheCrop) {
  const StreamKey base{11, 4, 123, 0};
  const auto crop = draw_view_params(AugmentConfig{}, base, kSource).crop;
  for (StreamKey changed :
       {StreamKey{12, 4, 123, 0}, StreamKey{11, 5, 123, 0}, StreamKey{11, 4, 124, 0}, StreamKey{11, 4, 123, 1}}) {
    EXPECT_NE(draw_view_params(AugmentConfig{}, changed, kSource).crop, crop);
  }
}

TEST(AugmentParams, NaturalOnlyTakesTheCentreSquareAndNothingElse) {
  const auto config = AugmentConfig::for_mode("natural-only");
  EXPECT_FALSE(config.augment);
  const auto params = draw_view_params(config, {1, 2, 3, 1}, kSource);
  EXPECT_EQ(params.crop, cv::Rect(99, 0, 256, 256));
  EXPECT_FALSE(params.flip || params.jitter || params.gray || params.blur || params.solarize);
}

TEST(AugmentParams, AugmentingModesAreAccepted) {
  EXPECT_TRUE(AugmentConfig::for_mode("combined").augment);
  EXPECT_TRUE(AugmentConfig::for_mode("augment-only").augment);
}

TEST(AugmentParams, UnknownModeIsAClearError) {
  try {
    AugmentConfig::for_mode("natural");
    FAIL() << "no error";
  } catch (const DataError& error) {
    EXPECT_NE(std::string(error.what()).find("natural-only"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace timclr::augment
