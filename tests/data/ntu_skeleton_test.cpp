// The .skeleton text format: malformed content is an error naming the file and line.
#include <gtest/gtest.h>

#include <cmath>

#include "libdata/core/error.hpp"
#include "libdata/ntu/skeleton.hpp"

using namespace timclr;

namespace {

std::string one_body_file(const std::string& joint_line) {
  std::string text = "1\n1\n72057594037931101 0 1 1 1 1 0 0.05 0.02 2\n25\n";
  for (int j = 0; j < 25; ++j) text += j == 7 ? joint_line + "\n" : "0.1 0.2 3.0 250.5 200.25 950.5 500.5 1 0 0 0 2\n";
  return text;
}

std::string error_of(const std::string& text) {
  try {
    ntu::parse_skeleton(text, "x.skeleton");
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Skeleton, ParsesTheOfficialLayoutIncludingNan) {
  const auto seq = ntu::parse_skeleton(one_body_file("nan -nan 3 1 2 3 4 1 0 0 0 1"), "x.skeleton");
  ASSERT_EQ(seq.frames.size(), 1u);
  ASSERT_EQ(seq.frames[0].bodies.size(), 1u);
  const auto& b = seq.frames[0].bodies[0];
  EXPECT_EQ(b.id, 72057594037931101ULL);
  ASSERT_EQ(b.joints.size(), 25u);
  EXPECT_FLOAT_EQ(b.joints[0].depth_y, 200.25f);
  EXPECT_TRUE(std::isnan(b.joints[7].x));
  EXPECT_EQ(b.joints[7].tracking_state, 1);
  EXPECT_TRUE(b.is_empty());  // a NaN joint makes the body unusable
}

TEST(Skeleton, ANonNumericJointValueNamesFileAndLine) {
  const std::string msg = error_of(one_body_file("0.1 0.2 abc 250 200 950 500 1 0 0 0 2"));
  EXPECT_NE(msg.find("x.skeleton:12"), std::string::npos) << msg;  // joint 8 is line 12
  EXPECT_NE(msg.find("'abc'"), std::string::npos) << msg;
}

TEST(Skeleton, AShortJointLineDoesNotSwallowTheNextOne) {
  const std::string msg = error_of(one_body_file("0.1 0.2 3.0 250 200"));
  EXPECT_NE(msg.find("x.skeleton:12"), std::string::npos) << msg;
}

TEST(Skeleton, ABadTrackingStateIsAnError) {
  EXPECT_NE(error_of(one_body_file("0.1 0.2 3.0 250 200 950 500 1 0 0 0 x2")).find("trackingState"), std::string::npos);
}

TEST(Skeleton, ImplausibleCountsAndTruncationNameTheLine) {
  EXPECT_NE(error_of("1\n99\n").find("x.skeleton:2: implausible body count"), std::string::npos) << error_of("1\n99\n");
  const std::string truncated = one_body_file("0.1 0.2 3.0 250 200 950 500 1 0 0 0 2").substr(0, 120);
  EXPECT_NE(error_of(truncated).find("x.skeleton:"), std::string::npos) << error_of(truncated);
  EXPECT_NE(error_of("1\n1\n").find("unexpected end of file"), std::string::npos) << error_of("1\n1\n");
}
