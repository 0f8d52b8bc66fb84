// Letterboxing (augment/letterbox.hpp): the transform and the image it makes.
#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "libdata/augment/letterbox.hpp"

namespace timclr::augment {
namespace {

TEST(Letterbox, CentresAndKeepsAspect) {
  const Letterbox l = letterbox_for({960, 540}, 416);
  EXPECT_DOUBLE_EQ(l.scale, 416.0 / 960);
  EXPECT_EQ(l.pad_x, 0);
  EXPECT_EQ(l.pad_y, std::floor((416 - 234) / 2.0));
  const Letterbox tall = letterbox_for({100, 400}, 200);
  EXPECT_DOUBLE_EQ(tall.scale, 0.5);
  EXPECT_EQ(tall.pad_x, 75);
  EXPECT_EQ(tall.pad_y, 0);
}

TEST(Letterbox, ImagePadsWithTheFillAndKeepsTheContentWhereTheTransformSays) {
  const cv::Mat source(40, 80, CV_8UC3, cv::Scalar(10, 20, 30));
  const cv::Mat out = letterbox_image(source, 64, cv::INTER_NEAREST, cv::Scalar::all(114));
  ASSERT_EQ(out.size(), cv::Size(64, 64));
  const Letterbox l = letterbox_for(source.size(), 64);  // scale 0.8, content rows 16..47
  EXPECT_EQ(l.pad_y, 16);
  EXPECT_EQ(out.at<cv::Vec3b>(0, 0), cv::Vec3b(114, 114, 114));
  EXPECT_EQ(out.at<cv::Vec3b>(15, 32), cv::Vec3b(114, 114, 114));
  EXPECT_EQ(out.at<cv::Vec3b>(16, 32), cv::Vec3b(10, 20, 30));
  EXPECT_EQ(out.at<cv::Vec3b>(47, 63), cv::Vec3b(10, 20, 30));
  EXPECT_EQ(out.at<cv::Vec3b>(48, 0), cv::Vec3b(114, 114, 114));
  // Depth: 16-bit, 0 = no reading outside the content.
  const cv::Mat depth(40, 80, CV_16UC1, cv::Scalar(1234));
  const cv::Mat d = letterbox_image(depth, 64, cv::INTER_NEAREST, cv::Scalar(0));
  EXPECT_EQ(d.at<std::uint16_t>(0, 0), 0);
  EXPECT_EQ(d.at<std::uint16_t>(30, 30), 1234);
}

}  // namespace
}  // namespace timclr::augment
