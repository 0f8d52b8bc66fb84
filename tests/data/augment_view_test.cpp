// Applying a view: the crop and flip are shared by RGB and depth, depth is never interpolated,
// the photometric steps do what PIL does, the same keys give the same bytes, and the float
// output follows the documented normalisation.
#include <gtest/gtest.h>

#include <cstring>
#include <set>
#include <vector>

#include <tbb/parallel_for.h>
#include <opencv2/core.hpp>

#include "libdata/augment/photometric.hpp"
#include "libdata/augment/view_transform.hpp"
#include "libdata/core/error.hpp"

namespace timclr::augment {
namespace {

constexpr std::uint16_t kBlockDepth = 3000;

// A 455 x 256 frame with a bright block at x in [20, 120) in RGB and the same block at a distinct
// depth, on a dark background at 1000 mm.
struct PlantedFrame {
  cv::Mat rgb = cv::Mat(256, 455, CV_8UC3, cv::Scalar(20, 20, 20));
  cv::Mat depth = cv::Mat(256, 455, CV_16UC1, cv::Scalar(1000));
  PlantedFrame() {
    rgb(cv::Rect(20, 16, 100, 200)).setTo(cv::Scalar(250, 240, 230));
    depth(cv::Rect(20, 16, 100, 200)).setTo(cv::Scalar(kBlockDepth));
  }
};

// Pure geometry: the crop 448 x 224 at (0, 16) halves x exactly, so a block with even edges maps to
// whole output pixels under both bilinear and nearest resizing.
ViewParams geometry_only(bool flip) {
  ViewParams params;
  params.crop = cv::Rect(0, 16, 448, 224);
  params.flip = flip;
  return params;
}

bool same_bytes(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && std::memcmp(a.data, b.data, a.total() * a.elemSize()) == 0;
}

TEST(AugmentView, FlipMovesTheBlockToTheRightInRgbAndDepthAlike) {
  const PlantedFrame frame;
  const View view = apply_view(geometry_only(true), AugmentConfig{}, frame.rgb, frame.depth);
  cv::Mat rgb_mask, depth_mask, gray;
  cv::extractChannel(view.rgb, gray, 0);
  rgb_mask = gray > 128;
  depth_mask = view.depth == kBlockDepth;
  EXPECT_EQ(cv::countNonZero(rgb_mask != depth_mask), 0) << "RGB and depth blocks differ";
  const cv::Rect right = cv::Rect(112, 0, 112, 224), left = cv::Rect(0, 0, 112, 224);
  EXPECT_EQ(cv::countNonZero(depth_mask(left)), 0);
  EXPECT_EQ(cv::countNonZero(depth_mask(right)), 50 * 200);  // 100 source columns, halved
}

TEST(AugmentView, UnflippedViewKeepsTheBlockOnTheLeftInRgbAndDepthAlike) {
  const PlantedFrame frame;
  const View view = apply_view(geometry_only(false), AugmentConfig{}, frame.rgb, frame.depth);
  cv::Mat gray;
  cv::extractChannel(view.rgb, gray, 0);
  const cv::Mat depth_mask = view.depth == kBlockDepth;
  EXPECT_EQ(cv::countNonZero((gray > 128) != depth_mask), 0);
  EXPECT_EQ(cv::countNonZero(depth_mask(cv::Rect(0, 0, 112, 224))), 50 * 200);
}

TEST(AugmentView, DrawnViewsShareFlipAndCropBetweenRgbAndDepth) {
  const PlantedFrame frame;
  AugmentConfig config;  // geometry only, so the RGB block stays a clean threshold
  config.jitter_p = config.gray_p = 0;
  config.blur_p = {0, 0};
  for (std::uint64_t pair = 0; pair < 200; ++pair) {
    const auto params = draw_view_params(config, {5, 0, pair, 0}, frame.rgb.size());
    const View view = apply_view(params, config, frame.rgb, frame.depth);
    cv::Mat gray;
    cv::extractChannel(view.rgb, gray, 0);
    // Away from the block edges (where bilinear mixes), bright RGB means block depth.
    const cv::Mat bright = gray > 200, dark = gray < 40;
    const cv::Mat block = view.depth == kBlockDepth;
    EXPECT_EQ(cv::countNonZero(bright & ~block), 0) << "pair " << pair;
    EXPECT_EQ(cv::countNonZero(dark & block), 0) << "pair " << pair;
  }
}

TEST(AugmentView, DepthValuesAreASubsetOfTheInputs) {
  cv::Mat rgb(256, 455, CV_8UC3, cv::Scalar(90, 100, 110));
  cv::Mat depth(256, 455, CV_16UC1);
  const std::vector<std::uint16_t> values = {0, 517, 1201, 2999, 4500, 7777};
  cv::RNG noise(3);
  for (int y = 0; y < depth.rows; ++y) {
    for (int x = 0; x < depth.cols; ++x) depth.at<std::uint16_t>(y, x) = values[noise.uniform(0, 6)];
  }
  const std::set<std::uint16_t> allowed(values.begin(), values.end());
  for (std::uint64_t pair = 0; pair < 50; ++pair) {
    const auto params = draw_view_params(AugmentConfig{}, {9, 1, pair, pair % 2}, rgb.size());
    const View view = apply_view(params, AugmentConfig{}, rgb, depth);
    std::set<std::uint16_t> seen(view.depth.begin<std::uint16_t>(), view.depth.end<std::uint16_t>());
    for (const auto value : seen) EXPECT_TRUE(allowed.count(value)) << value << " in pair " << pair;
  }
}

TEST(AugmentView, MissingDepthStaysZero) {
  const PlantedFrame frame;
  const cv::Mat empty = cv::Mat::zeros(frame.depth.size(), CV_16UC1);
  const auto params = draw_view_params(AugmentConfig{}, {1, 0, 0, 0}, empty.size());
  EXPECT_EQ(cv::countNonZero(apply_view(params, AugmentConfig{}, frame.rgb, empty).depth), 0);
}

TEST(AugmentView, OutputIsSquareOfTheConfiguredSize) {
  const PlantedFrame frame;
  AugmentConfig config;
  config.size = 96;
  const View view =
      apply_view(draw_view_params(config, {1, 0, 0, 1}, frame.rgb.size()), config, frame.rgb, frame.depth);
  EXPECT_EQ(view.rgb.size(), cv::Size(96, 96));
  EXPECT_EQ(view.depth.size(), cv::Size(96, 96));
  EXPECT_EQ(view.rgb.type(), CV_8UC3);
  EXPECT_EQ(view.depth.type(), CV_16UC1);
}

TEST(AugmentView, SameKeysGiveIdenticalBytesOnAnyThread) {
  cv::Mat rgb(256, 455, CV_8UC3), depth(256, 455, CV_16UC1);
  cv::randu(rgb, 0, 256);
  cv::randu(depth, 0, 8000);
  const AugmentConfig config;
  std::vector<View> first(64), second(64);
  auto make = [&](std::vector<View>& out, std::size_t i) {
    out[i] = apply_view(draw_view_params(config, {2, 7, i, i % 2}, rgb.size()), config, rgb, depth);
  };
  for (std::size_t i = 0; i < 64; ++i) make(first, i);
  tbb::parallel_for(std::size_t{0}, std::size_t{64}, [&](std::size_t i) { make(second, 63 - i); });
  for (std::size_t i = 0; i < 64; ++i) {
    EXPECT_TRUE(same_bytes(first[i].rgb, second[i].rgb)) << i;
    EXPECT_TRUE(same_bytes(first[i].depth, second[i].depth)) << i;
  }
}

TEST(AugmentView, DepthOfAnotherSizeIsAClearError) {
  const PlantedFrame frame;
  const cv::Mat small(100, 100, CV_16UC1, cv::Scalar(0));
  try {
    apply_view(geometry_only(false), AugmentConfig{}, frame.rgb, small);
    FAIL() << "no error";
  } catch (const DataError& error) {
    EXPECT_NE(std::string(error.what()).find("registered"), std::string::npos) << error.what();
  }
}

TEST(AugmentView, CropOutsideTheFrameIsAClearError) {
  const PlantedFrame frame;
  ViewParams params;
  params.crop = cv::Rect(400, 0, 100, 100);
  EXPECT_THROW(apply_view(params, AugmentConfig{}, frame.rgb, frame.depth), DataError);
}

TEST(AugmentPhotometric, SolarizeInvertsFromTheThresholdUp) {
  cv::Mat rgb(1, 3, CV_8UC3);
  rgb.at<cv::Vec3b>(0, 0) = {127, 128, 255};
  rgb.at<cv::Vec3b>(0, 1) = {0, 10, 200};
  rgb.at<cv::Vec3b>(0, 2) = {129, 1, 2};
  solarize(rgb, 128);
  EXPECT_EQ(rgb.at<cv::Vec3b>(0, 0), cv::Vec3b(127, 127, 0));
  EXPECT_EQ(rgb.at<cv::Vec3b>(0, 1), cv::Vec3b(0, 10, 55));
  EXPECT_EQ(rgb.at<cv::Vec3b>(0, 2), cv::Vec3b(126, 1, 2));
}

TEST(AugmentPhotometric, BrightnessScalesAndTruncatesLikePil) {
  cv::Mat rgb(1, 1, CV_8UC3, cv::Scalar(101, 200, 3));
  adjust_brightness(rgb, 1.5);
  EXPECT_EQ(rgb.at<cv::Vec3b>(0, 0), cv::Vec3b(151, 255, 4));
}

TEST(AugmentPhotometric, ContrastBlendsTowardsTheMeanLuma) {
  cv::Mat rgb(1, 2, CV_8UC3);
  rgb.at<cv::Vec3b>(0, 0) = {0, 0, 0};
  rgb.at<cv::Vec3b>(0, 1) = {200, 200, 200};
  adjust_contrast(rgb, 0.5);  // mean luma 100
  EXPECT_EQ(rgb.at<cv::Vec3b>(0, 0), cv::Vec3b(50, 50, 50));
  EXPECT_EQ(rgb.at<cv::Vec3b>(0, 1), cv::Vec3b(150, 150, 150));
}

TEST(AugmentPhotometric, ZeroSaturationAndGrayscaleGiveEqualChannels) {
  for (const bool use_gray : {false, true}) {
    cv::Mat rgb(8, 8, CV_8UC3);
    cv::randu(rgb, 0, 256);
    use_gray ? to_grayscale(rgb) : adjust_saturation(rgb, 0.0);
    std::vector<cv::Mat> channels;
    cv::split(rgb, channels);
    EXPECT_EQ(cv::countNonZero(channels[0] != channels[1]), 0);
    EXPECT_EQ(cv::countNonZero(channels[1] != channels[2]), 0);
  }
}

TEST(AugmentPhotometric, HueShiftOfHalfATurnMovesRedTowardsCyan) {
  cv::Mat rgb(1, 1, CV_8UC3, cv::Scalar(255, 0, 0));
  adjust_hue(rgb, 0.5);
  const auto pixel = rgb.at<cv::Vec3b>(0, 0);
  EXPECT_LT(pixel[0], 10);
  EXPECT_GT(pixel[1], 245);
  EXPECT_GT(pixel[2], 245);
}

TEST(AugmentPhotometric, BlurKernelCoversThreeSigma) {
  EXPECT_EQ(blur_kernel_size(0.1), 3);
  EXPECT_EQ(blur_kernel_size(1.0), 7);
  EXPECT_EQ(blur_kernel_size(2.0), 13);
}

TEST(AugmentPhotometric, BlurSmoothsAnEdgeButKeepsAFlatImage) {
  cv::Mat flat(32, 32, CV_8UC3, cv::Scalar(77, 88, 99)), flat_copy = flat.clone();
  gaussian_blur(flat, 2.0);
  EXPECT_TRUE(same_bytes(flat, flat_copy));
  cv::Mat edge(32, 32, CV_8UC3, cv::Scalar(0, 0, 0));
  edge(cv::Rect(16, 0, 16, 32)).setTo(cv::Scalar(255, 255, 255));
  gaussian_blur(edge, 2.0);
  const auto mid = edge.at<cv::Vec3b>(10, 15)[0];
  EXPECT_GT(mid, 60);
  EXPECT_LT(mid, 200);
}

TEST(AugmentPhotometric, StepsNeverWriteIntoAnotherMatSharingTheInput) {
  cv::Mat rgb(16, 16, CV_8UC3);
  cv::randu(rgb, 0, 256);
  const cv::Mat alias = rgb, before = rgb.clone();  // alias shares rgb's buffer
  adjust_saturation(rgb, 1.2);
  cv::Mat next(16, 16, CV_8UC3);
  cv::randu(next, 0, 256);
  gaussian_blur(next, 1.5);  // would reuse the buffer `alias` still holds, were it kept as scratch
  adjust_saturation(next, 0.5);
  EXPECT_TRUE(same_bytes(alias, before));
}

TEST(AugmentView, ReusedOutputGivesTheSameBytesAsAFreshOne) {
  const PlantedFrame frame;
  View reused;
  for (std::uint64_t pair = 0; pair < 20; ++pair) {
    const auto params = draw_view_params(AugmentConfig{}, {3, 0, pair, pair % 2}, frame.rgb.size());
    apply_view_into(params, AugmentConfig{}, frame.rgb, frame.depth, reused);
    const View fresh = apply_view(params, AugmentConfig{}, frame.rgb, frame.depth);
    EXPECT_TRUE(same_bytes(reused.rgb, fresh.rgb)) << pair;
    EXPECT_TRUE(same_bytes(reused.depth, fresh.depth)) << pair;
  }
}

TEST(AugmentNormalize, RgbIsChwWithImagenetStatistics) {
  cv::Mat rgb(1, 2, CV_8UC3);
  rgb.at<cv::Vec3b>(0, 0) = {0, 255, 128};
  rgb.at<cv::Vec3b>(0, 1) = {255, 0, 0};
  std::vector<float> out(6);
  normalize_rgb(rgb, out.data());
  EXPECT_NEAR(out[0], (0.0f - 0.485f) / 0.229f, 1e-5);             // R of pixel 0
  EXPECT_NEAR(out[1], (1.0f - 0.485f) / 0.229f, 1e-5);             // R of pixel 1
  EXPECT_NEAR(out[2], (1.0f - 0.456f) / 0.224f, 1e-5);             // G plane
  EXPECT_NEAR(out[4], (128.0f / 255.0f - 0.406f) / 0.225f, 1e-5);  // B plane
}

TEST(AugmentNormalize, DepthIsMillimetresOverTenThousandClipped) {
  cv::Mat depth(1, 4, CV_16UC1);
  depth.at<std::uint16_t>(0) = 0;
  depth.at<std::uint16_t>(1) = 5000;
  depth.at<std::uint16_t>(2) = 10000;
  depth.at<std::uint16_t>(3) = 65535;
  std::vector<float> out(4);
  normalize_depth(depth, out.data());
  EXPECT_EQ(out[0], 0.0f);
  EXPECT_NEAR(out[1], 0.5f, 1e-6);
  EXPECT_EQ(out[2], 1.0f);
  EXPECT_EQ(out[3], 1.0f);
}

}  // namespace
}  // namespace timclr::augment
