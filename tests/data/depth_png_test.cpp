// The generators' fast depth PNG writer gives standard 16-bit PNGs that OpenCV reads back exactly.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "libdata/core/error.hpp"
#include "libdata/core/random.hpp"
#include "libdata/depth/depth_png.hpp"
#include "support/test_support.hpp"

using namespace timclr;

TEST(DepthPng, RoundTripsEveryValueThroughOpenCv) {
  for (const cv::Size size : {cv::Size(512, 424), cv::Size(1, 1), cv::Size(7, 3)}) {
    cv::Mat depth(size, CV_16UC1);
    KeyedRandom r(static_cast<std::uint64_t>(size.area()));
    for (int y = 0; y < depth.rows; ++y)
      for (int x = 0; x < depth.cols; ++x)  // edges of the byte arithmetic, and random values
        depth.at<std::uint16_t>(y, x) = (x + y) % 5 == 0 ? static_cast<std::uint16_t>((x % 2) ? 65535 : 0)
                                                         : static_cast<std::uint16_t>(r.modulo(65536));
    const std::string png = depth::encode_depth_png(depth);
    const cv::Mat back = cv::imdecode(std::vector<uchar>(png.begin(), png.end()), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(back.type(), CV_16UC1) << size;
    ASSERT_EQ(back.size(), size);
    EXPECT_EQ(cv::countNonZero(back != depth), 0) << size;
  }
}

TEST(DepthPng, OtherTypesAndUnwritablePathsAreClearErrors) {
  EXPECT_NE(test::data_error_of([] {
              depth::encode_depth_png(cv::Mat(4, 4, CV_8UC1, cv::Scalar(1)));
            }).find("not 16-bit single-channel"),
            std::string::npos);
  const std::string e = test::data_error_of(
      [] { depth::write_depth_png("/nonexistent/dir/d.png", cv::Mat(4, 4, CV_16UC1, cv::Scalar(1))); });
  EXPECT_NE(e.find("/nonexistent/dir/d.png"), std::string::npos) << e;
}
