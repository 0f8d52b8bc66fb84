// Pair retrieval's matchers (eval/retrieval.hpp): the two that learned nothing, on pairs whose
// answer is known, and the depth trunk of an encoder that takes ColorJet depth.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "libdata/shards/pair_record.hpp"
#include "liblearn/backbones/colorjet.hpp"
#include "liblearn/eval/retrieval.hpp"

namespace timclr::learn {
namespace {

// Videos of one flat colour and one depth each (both a function of the video); view 2 is view 1
// mirrored left to right when `mirror`, else view 1 with a faint pattern added.
class FlatPairs : public shards::PairSource {
 public:
  FlatPairs(std::size_t count, bool mirror) {
    cv::RNG rng(7);
    for (std::size_t i = 0; i < count; ++i) {
      shards::PairRecord r;
      // A colour and a depth of their own histogram bins per video (8 bins a channel, 156 mm a
      // depth bin), so no two videos tie.
      const auto k = static_cast<int>(i);
      const cv::Scalar colour(16 + 32 * (k % 8), 16 + 32 * ((k / 8) % 8), 80 + rng.uniform(0, 16));
      r.rgb[0] = cv::Mat(64, 64, CV_8UC3, colour);
      r.depth[0] = cv::Mat(64, 64, CV_16UC1, cv::Scalar(500 + 160 * static_cast<double>(i)));
      // A bright bar on the left third: mirroring moves it, and leaves the histograms as they are.
      r.rgb[0](cv::Rect(0, 0, 20, 64)).setTo(cv::Scalar(255, 255, 255));
      if (mirror) {
        cv::flip(r.rgb[0], r.rgb[1], 1);
        cv::flip(r.depth[0], r.depth[1], 1);
      } else {
        r.rgb[1] = r.rgb[0].clone();
        r.depth[1] = r.depth[0].clone();
        r.rgb[1].at<cv::Vec3b>(5, 5) = cv::Vec3b(0, 0, 0);
      }
      r.meta.sample = "S001C001P001R001A" + std::string(i < 10 ? "00" : "0") + std::to_string(i);
      r.meta.t2 = 50;
      pairs_.push_back(r);
    }
  }
  std::size_t size() const override { return pairs_.size(); }
  shards::PairRecord read(std::size_t i) const override { return pairs_.at(i); }

 private:
  std::vector<shards::PairRecord> pairs_;
};

TEST(Retrieval, BaselinesFindPairsTheirPixelsGiveAway) {
  const FlatPairs same(24, false);
  const auto s = pair_retrieval({thumbnail_matcher(), histogram_matcher()}, same, 32);
  ASSERT_EQ(s.size(), 2u);
  for (const auto& m : s) {
    ASSERT_EQ(m.size(), 3u);
    EXPECT_EQ(m[0].representation, "rgbd");
    EXPECT_EQ(m[0].candidates, 24u);
    EXPECT_DOUBLE_EQ(m[0].top1, 1.0);  // one colour and one depth per video
    EXPECT_DOUBLE_EQ(m[1].top1, 1.0);
    EXPECT_DOUBLE_EQ(m[0].video_top1, 1.0);
  }
  // Mirrored second views: the histograms do not move, the thumbnails do (the bar changes side,
  // which costs the colour thumbnail more than the flat colour gains).
  const FlatPairs mirrored(24, true);
  const auto m = pair_retrieval({thumbnail_matcher(), histogram_matcher()}, mirrored, 32);
  EXPECT_DOUBLE_EQ(m[1][1].top1, 1.0);  // histogram, rgb
  EXPECT_DOUBLE_EQ(m[1][2].top1, 1.0);  // histogram, depth (one value per video)
  EXPECT_LT(m[0][1].top1, 1.0);         // thumbnail, rgb
  EXPECT_DOUBLE_EQ(m[0][2].top1, 1.0);  // thumbnail, depth: flat depth mirrors onto itself
}

// A matcher that scores every candidate alike ranks a pair in the middle, not first.
TEST(Retrieval, TiesRankInTheMiddle) {
  Matcher flat;
  flat.name = "flat";
  flat.features = [](const torch::Tensor& rgb, const torch::Tensor&) {
    const auto z = torch::zeros({rgb.size(0), 4});
    return std::array<torch::Tensor, 3>{z, z, z};
  };
  flat.similarity = [](const torch::Tensor& a, const torch::Tensor& b) { return torch::zeros({a.size(0), b.size(0)}); };
  const FlatPairs pairs(12, false);
  const auto s = pair_retrieval({flat}, pairs, 32);
  EXPECT_DOUBLE_EQ(s[0][0].top1, 0.0);  // mid-rank 5.5 of 12
  EXPECT_DOUBLE_EQ(s[0][0].top5, 0.0);
}

TEST(Retrieval, HistogramsSumToOnePerModality) {
  const auto rgb = torch::randn({3, 3, 16, 16});
  const auto depth = torch::rand({3, 1, 16, 16});
  const auto f = histogram_matcher().features(rgb, depth);
  EXPECT_EQ(f[1].size(1), 512);
  EXPECT_EQ(f[2].size(1), 64);
  EXPECT_TRUE(torch::allclose(f[1].sum(1), torch::ones({3})));
  EXPECT_TRUE(torch::allclose(f[0].sum(1), 2 * torch::ones({3})));
  // Intersection of a histogram with itself is its mass; with a disjoint one, 0.
  const auto sim = histogram_matcher().similarity(f[2], f[2]);
  EXPECT_TRUE(torch::allclose(sim.diagonal(), torch::ones({3})));
  const auto a = torch::tensor({{1.0f, 0.0f}}), b = torch::tensor({{0.0f, 1.0f}});
  EXPECT_FLOAT_EQ(histogram_matcher().similarity(a, b).item<float>(), 0.0f);
  // The thumbnail's similarity orders by squared L2 distance.
  const auto t = thumbnail_matcher().similarity(torch::tensor({{0.0f, 0.0f}}), torch::tensor({{3.0f, 4.0f}}));
  EXPECT_FLOAT_EQ(t.item<float>(), -25.0f);
}

TEST(Retrieval, ColorJetDepthEncoderTakesThreeChannelsAndScores) {
  EncoderConfig c;
  c.width = 0.125;
  c.depth_encoding = "colorjet";
  RgbdEncoder encoder(c);
  EXPECT_EQ(encoder->depth_trunk_module()->named_parameters()["conv1.weight"].size(1), 3);
  const auto reps = encoder->forward(torch::randn({2, 3, 32, 32}), torch::rand({2, 1, 32, 32}));
  EXPECT_EQ(reps.depth.size(0), 2);
  // Depth 0 (no reading) is black in the ColorJet image, as the detector's.
  EXPECT_EQ(colorjet(torch::zeros({1, 1, 2, 2})).abs().sum().item<float>(), 0.0f);
  c.depth_encoding = "jet";
  EXPECT_THROW(RgbdEncoder{c}, std::exception);
  const FlatPairs same(8, false);
  const auto s = pair_retrieval(encoder, same, 32, torch::kCPU);
  EXPECT_EQ(s.size(), 3u);
}

}  // namespace
}  // namespace timclr::learn
