// VideoReader on damaged input and its seeking contract: broken timestamps, truncated and garbage files,
// indices past the end, and keyframe seeks that skip the gap instead of decoding it.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "libdata/core/error.hpp"
#include "libdata/video/video_reader.hpp"
#include "support/test_support.hpp"

using timclr::DataError;
using timclr::test::opencv_doc_video;
using timclr::test::run_command;
using timclr::test::ScratchDir;
using timclr::video::probe_video;
using timclr::video::VideoReader;

namespace {

std::string make_video(const ScratchDir& dir, const std::string& name, const std::string& recipe) {
  const std::string path = (dir / name).string();
  const auto r = run_command("ffmpeg -v error -y -f lavfi -i " + recipe + " " + path);
  EXPECT_EQ(r.status, 0) << r.output;
  return path;
}

// What ffmpeg itself outputs for the file with -vsync 0 (the frame=N of its final progress line).
long ffmpeg_frame_count(const std::string& video) {
  const auto r = run_command("ffmpeg -nostdin -i " + video + " -map 0:v:0 -vsync 0 -f null - 2>&1");
  std::smatch m;
  long last = -1;
  std::string text = r.output;
  const std::regex frame_re(R"(frame=\s*(\d+))");
  for (std::sregex_iterator it(text.begin(), text.end(), frame_re), end; it != end; ++it) last = std::stol((*it)[1]);
  return last;
}

std::string message_of(const std::function<void()>& body) {
  try {
    body();
  } catch (const DataError& e) {
    return e.what();
  }
  return "(no DataError)";
}

}  // namespace

TEST(VideoRobustness, BrokenTimestampsCountAsManyFramesAsFfmpeg) {
  const std::string bugy = opencv_doc_video("Megamind_bugy.avi");
  if (bugy.empty()) GTEST_SKIP() << "opencv-doc not installed";
  VideoReader reader(bugy);
  EXPECT_FALSE(reader.info().index_verified);  // most packets carry no timestamp
  EXPECT_EQ(reader.count_frames(), ffmpeg_frame_count(bugy));
}

TEST(VideoRobustness, BrokenTimestampsStillGiveRandomAccessByDecodingFromTheStart) {
  const std::string bugy = opencv_doc_video("Megamind_bugy.avi");
  if (bugy.empty()) GTEST_SKIP() << "opencv-doc not installed";
  VideoReader reader(bugy);
  const cv::Mat late = reader.read_frame(200);
  const cv::Mat early = reader.read_frame(10);  // behind the current position: decodes again from frame 0
  EXPECT_EQ(late.size(), cv::Size(720, 528));
  EXPECT_EQ(early.size(), cv::Size(720, 528));
  EXPECT_EQ(reader.stats().seeks, 0);
  EXPECT_GE(reader.stats().restarts, 1);
}

TEST(VideoRobustness, TruncatedFileYieldsFewerFramesWithoutCrashing) {
  ScratchDir dir("video-truncated");
  const std::string whole = make_video(dir, "whole.avi", "testsrc2=size=320x240:rate=30 -frames:v 60 -c:v mpeg4");
  const std::string half = (dir / "half.avi").string();
  std::filesystem::copy_file(whole, half);
  std::filesystem::resize_file(half, std::filesystem::file_size(whole) / 2);
  VideoReader reader(half);
  std::vector<long> all(60);
  for (long i = 0; i < 60; ++i) all[i] = i;
  const auto delivered = reader.read_frames(all, [](long, const cv::Mat&) {});
  EXPECT_GT(delivered.size(), 0u);
  EXPECT_LT(delivered.size(), 60u);
  EXPECT_EQ(VideoReader(half).count_frames(), static_cast<long>(delivered.size()));
}

TEST(VideoRobustness, GarbageFileIsADataErrorNamingIt) {
  ScratchDir dir("video-garbage");
  const std::string garbage = (dir / "garbage.avi").string();
  std::ofstream(garbage) << std::string(4096, 'x');
  EXPECT_NE(message_of([&] { VideoReader reader(garbage); }).find(garbage), std::string::npos);
  EXPECT_NE(message_of([&] { probe_video(garbage); }).find(garbage), std::string::npos);
}

TEST(VideoRobustness, MissingFileIsADataErrorNamingIt) {
  EXPECT_NE(message_of([] { probe_video("/nonexistent/clip.avi"); }).find("/nonexistent/clip.avi"), std::string::npos);
}

TEST(VideoRobustness, WantedIndicesPastTheEndAreSimplyNotDelivered) {
  ScratchDir dir("video-past-end");
  const std::string video = make_video(dir, "v.mkv", "testsrc2=size=160x120:rate=30 -frames:v 30 -c:v libx264 -g 10");
  VideoReader reader(video);
  const auto delivered = reader.read_frames({5, 29, 30, 1000}, [](long, const cv::Mat&) {});
  EXPECT_EQ(delivered, (std::vector<long>{5, 29}));
}

TEST(VideoRobustness, ReadFramePastTheEndIsADataErrorNamingFileAndFrame) {
  ScratchDir dir("video-past-end-one");
  const std::string video = make_video(dir, "v.avi", "testsrc2=size=160x120:rate=30 -frames:v 30 -c:v mpeg4");
  VideoReader reader(video);
  const std::string message = message_of([&] { reader.read_frame(30); });
  EXPECT_NE(message.find(video), std::string::npos) << message;
  EXPECT_NE(message.find("frame 30"), std::string::npos) << message;
}

TEST(VideoRobustness, ReadFramesSeeksOverGapsThatHoldAKeyframe) {
  ScratchDir dir("video-seek");
  const std::string video =
      make_video(dir, "v.mkv", "testsrc2=size=160x120:rate=30 -frames:v 300 -c:v libx264 -g 25 -bf 2");
  VideoReader reader(video);
  ASSERT_TRUE(reader.info().index_verified);
  const auto delivered = reader.read_frames({3, 290}, [](long, const cv::Mat&) {});
  EXPECT_EQ(delivered, (std::vector<long>{3, 290}));
  EXPECT_EQ(reader.stats().seeks, 1);
  EXPECT_LT(reader.stats().frames_decoded, 60);  // 4 before frame 3, then from keyframe 275 to 290 (+ B-frames)
  EXPECT_TRUE(reader.info().index_verified);
}

TEST(VideoRobustness, ReadFramesStopsAfterTheLastWantedFrame) {
  ScratchDir dir("video-stop");
  const std::string video = make_video(dir, "v.avi", "testsrc2=size=160x120:rate=30 -frames:v 200 -c:v mpeg4 -g 250");
  VideoReader reader(video);
  reader.read_frames({0, 10}, [](long, const cv::Mat&) {});
  EXPECT_LE(reader.stats().frames_decoded, 11);
}

TEST(VideoRobustness, ProbeReportsKeyframesAndPacketsWithoutDecoding) {
  ScratchDir dir("video-probe");
  const std::string video = make_video(dir, "v.avi", "testsrc2=size=160x120:rate=30 -frames:v 50 -c:v mpeg4 -g 10");
  const auto info = probe_video(video);
  EXPECT_EQ(info.container, "avi");
  EXPECT_EQ(info.codec, "mpeg4");
  EXPECT_EQ(info.width, 160);
  EXPECT_EQ(info.height, 120);
  EXPECT_DOUBLE_EQ(info.fps, 30.0);
  EXPECT_EQ(info.packets, 50);
  EXPECT_TRUE(info.index_verified);
  EXPECT_EQ(info.keyframes, (std::vector<long>{0, 10, 20, 30, 40}));
}

TEST(VideoRobustness, SizeWithOnlyOneDimensionIsADataError) {
  ScratchDir dir("video-size");
  const std::string video = make_video(dir, "v.avi", "testsrc2=size=160x120:rate=30 -frames:v 5 -c:v mpeg4");
  timclr::video::DecoderOptions options;
  options.width = 64;
  EXPECT_NE(message_of([&] { VideoReader reader(video, options); }).find(video), std::string::npos);
}

TEST(VideoRobustness, WantedIndicesOutOfOrderAreRejected) {
  ScratchDir dir("video-order");
  const std::string video = make_video(dir, "v.avi", "testsrc2=size=160x120:rate=30 -frames:v 5 -c:v mpeg4");
  VideoReader reader(video);
  const auto ignore = [](long, const cv::Mat&) {};
  EXPECT_THROW(reader.read_frames({3, 1}, ignore), std::invalid_argument);
  EXPECT_THROW(reader.read_frames({2, 2}, ignore), std::invalid_argument);
  EXPECT_THROW(reader.read_frames({-1}, ignore), std::invalid_argument);
}

TEST(VideoRobustness, ReadFramesAgainRewindsToEarlierFrames) {
  ScratchDir dir("video-rewind");
  const std::string video = make_video(dir, "v.mkv", "testsrc2=size=160x120:rate=30 -frames:v 60 -c:v libx264 -g 10");
  VideoReader reader(video);
  std::vector<cv::Mat> first, second;
  reader.read_frames({5, 40}, [&](long, const cv::Mat& rgb) { first.push_back(rgb.clone()); });
  reader.read_frames({5, 40}, [&](long, const cv::Mat& rgb) { second.push_back(rgb.clone()); });
  ASSERT_EQ(first.size(), 2u);
  ASSERT_EQ(second.size(), 2u);
  for (int i = 0; i < 2; ++i) EXPECT_EQ(cv::norm(first[i], second[i], cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(first[0], first[1], cv::NORM_INF), 0.0);  // distinct frames, so the check above can fail
}
