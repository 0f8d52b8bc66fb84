// The contact sheet: one row per pair with both frames, their colour-mapped depth and the two
// augmented views; missing depth is black.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "libdata/core/error.hpp"
#include "libdata/shards/preview.hpp"
#include "support/test_support.hpp"

namespace timclr::shards {
namespace {

class GrayPairs : public PairSource {
 public:
  explicit GrayPairs(std::size_t count) : count_(count) {}
  std::size_t size() const override { return count_; }
  PairRecord read(std::size_t i) const override {
    PairRecord record;
    for (int t = 0; t < 2; ++t) {
      record.rgb[t] = cv::Mat(90, 160, CV_8UC3, cv::Scalar(100, 120, 140));
      record.depth[t] = cv::Mat(90, 160, CV_16UC1, cv::Scalar(2000 + 100 * static_cast<int>(i)));
    }
    record.meta.sample = "S001C002P003R001A004";
    record.meta.t1 = 5;
    record.meta.t2 = 55;
    return record;
  }

 private:
  std::size_t count_;
};

PreviewConfig small_preview(std::size_t pairs) {
  PreviewConfig config;
  config.pairs = pairs;
  config.cell_height = 64;
  config.augment.size = 64;
  return config;
}

TEST(AugmentPreview, SheetHasOneRowPerPairAndEightColumns) {
  const GrayPairs source(10);
  const cv::Mat sheet = render_contact_sheet(source, small_preview(3));
  // Columns: 4 frames 16:9 at height 64 (113 px) and 4 square views (64 px), with 4 px gaps.
  EXPECT_EQ(sheet.cols, 4 * 113 + 4 * 64 + 9 * 4);
  EXPECT_EQ(sheet.rows, 22 + 3 * (22 + 64 + 4) + 22);  // titles, rows, depth legend
  EXPECT_EQ(sheet.type(), CV_8UC3);
}

TEST(AugmentPreview, RowsAreCappedBySourceSize) {
  const GrayPairs source(2);
  EXPECT_EQ(render_contact_sheet(source, small_preview(8)).rows, 22 + 2 * (22 + 64 + 4) + 22);
}

TEST(AugmentPreview, MissingDepthIsBlackAndValidDepthIsColoured) {
  cv::Mat depth(2, 2, CV_16UC1, cv::Scalar(0));
  depth.at<std::uint16_t>(0, 1) = 2500;
  const cv::Mat colour = depth::colorize_depth(depth, 500, 4500);
  EXPECT_EQ(colour.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 0));
  EXPECT_NE(colour.at<cv::Vec3b>(0, 1), cv::Vec3b(0, 0, 0));
}

TEST(AugmentPreview, WritesAPngThatReadsBack) {
  const GrayPairs source(4);
  test::ScratchDir dir("preview");
  const auto out = dir / "sheet.png";
  EXPECT_EQ(write_contact_sheet(source, small_preview(4), out), 4u);
  const cv::Mat back = cv::imread(out.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(back.empty());
  EXPECT_EQ(back.size(), render_contact_sheet(source, small_preview(4)).size());
}

TEST(AugmentPreview, EmptySourceIsAClearError) {
  const GrayPairs source(0);
  EXPECT_THROW(render_contact_sheet(source, small_preview(4)), DataError);
}

}  // namespace
}  // namespace timclr::shards
