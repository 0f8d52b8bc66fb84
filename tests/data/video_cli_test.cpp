// `timclr video probe` and `timclr video frame`: what users run to check what the decoder sees.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "support/test_support.hpp"

using timclr::test::exits_saying;
using timclr::test::run_command;
using timclr::test::run_timclr;
using timclr::test::ScratchDir;

namespace {

class VideoCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto r = run_command(
        "ffmpeg -v error -y -f lavfi -i testsrc2=size=160x120:rate=30 -frames:v 40 -c:v mpeg4 "
        "-g 10 " +
        video_);
    ASSERT_EQ(r.status, 0) << r.output;
  }
  ScratchDir dir_{"video-cli"};
  std::string video_ = (dir_ / "clip.avi").string();
};

}  // namespace

TEST_F(VideoCli, ProbePrintsFrameCountKeyframesAndIndexCheck) {
  ASSERT_TRUE(exits_saying(run_timclr("video probe " + video_), 0,
                           {"codec mpeg4\n", "size 160x120\n", "packets 40\n", "frames 40\n", "keyframes 0,10,20,30\n",
                            "index_verified yes\n"}));
}

TEST_F(VideoCli, FrameWritesPngWithFfmpegsColours) {
  const std::string png = (dir_ / "f.png").string();
  const auto r = run_timclr("video frame " + video_ + " --index 17 --out " + png);
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string raw = (dir_ / "f.rgb").string();
  ASSERT_EQ(run_command("ffmpeg -v error -i " + video_ +
                        " -vf \"select=eq(n\\,17)\" -vsync 0 -pix_fmt rgb24 -f rawvideo " + raw)
                .status,
            0);
  std::ifstream in(raw, std::ios::binary);
  const std::string expected((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  cv::Mat rgb;
  cv::cvtColor(cv::imread(png, cv::IMREAD_COLOR), rgb, cv::COLOR_BGR2RGB);
  ASSERT_EQ(rgb.size(), cv::Size(160, 120));
  ASSERT_TRUE(rgb.isContinuous());
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(rgb.data), rgb.total() * 3), expected);
}

TEST_F(VideoCli, FrameScalesToTheRequestedSize) {
  const std::string png = (dir_ / "small.png").string();
  const auto r = run_timclr("video frame " + video_ + " --index 3 --size 64x48 --out " + png);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(cv::imread(png, cv::IMREAD_COLOR).size(), cv::Size(64, 48));
}

TEST_F(VideoCli, FramePastTheEndFailsNamingTheFrame) {
  EXPECT_TRUE(exits_saying(run_timclr("video frame " + video_ + " --index 40 --out " + (dir_ / "x.png").string()), 1,
                           {"frame 40", video_}));
}

TEST_F(VideoCli, BadSizeIsAnError) {
  EXPECT_TRUE(exits_saying(
      run_timclr("video frame " + video_ + " --index 0 --size 64 --out " + (dir_ / "x.png").string()), 1, {"--size"}));
}

TEST_F(VideoCli, ProbeOfGarbageFailsNamingTheFile) {
  const std::string garbage = (dir_ / "garbage.mp4").string();
  std::ofstream(garbage) << "not a video";
  EXPECT_TRUE(exits_saying(run_timclr("video probe " + garbage), 1, {garbage}));
}
