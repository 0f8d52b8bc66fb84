// The contact sheet draws each pair's views with the pair's plan index when the source stores one
// (as training and `pairs build --views` do), and with its source index otherwise.
#include <gtest/gtest.h>

#include "libdata/shards/preview.hpp"

namespace timclr::shards {
namespace {

// Two pairs with the same textured frames; pair 0 says it is plan pair 1, pair 1 has no plan index.
class TwinPairs : public PairSource {
 public:
  std::size_t size() const override { return 2; }
  PairRecord read(std::size_t i) const override {
    PairRecord record;
    for (int t = 0; t < 2; ++t) {
      record.rgb[t] = cv::Mat(90, 160, CV_8UC3);
      record.rgb[t].forEach<cv::Vec3b>([](cv::Vec3b& px, const int* p) {
        px = cv::Vec3b(static_cast<uchar>(p[1] * 3), static_cast<uchar>(p[0] * 5), static_cast<uchar>(p[0] ^ p[1]));
      });
      record.depth[t] = cv::Mat(90, 160, CV_16UC1, cv::Scalar(2000));
    }
    record.meta.sample = "S001C002P003R001A004";
    record.meta.t1 = 5;
    record.meta.t2 = 55;
    record.meta.plan_pair = i == 0 ? 1 : -1;
    return record;
  }
};

TEST(ShardPreview, ViewsAreKeyedOnThePlanPairWhenTheSourceHasOne) {
  PreviewConfig config;
  config.pairs = 2;
  config.cell_height = 64;
  config.augment.size = 64;
  const cv::Mat sheet = render_contact_sheet(TwinPairs(), config);
  // Layout: a 22 px title row, then per pair a 22 px label above 64 px of images and a 4 px gap.
  // Below the labels both rows must be the same picture: both are keyed on pair 1.
  const auto images = [&](int row) { return sheet(cv::Rect(0, 22 + row * (22 + 64 + 4) + 22, sheet.cols, 64)); };
  EXPECT_EQ(cv::norm(images(0), images(1), cv::NORM_INF), 0);
}

}  // namespace
}  // namespace timclr::shards
