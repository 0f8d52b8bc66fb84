// VideoReader: decoded frame N is byte for byte what `ffmpeg -vf "select=eq(n\,N)" -vsync 0 -pix_fmt rgb24` writes,
// through sequential decode and random access, at native and scaled sizes, on generated videos and vtest.avi.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <map>

#include "libdata/core/error.hpp"
#include "libdata/video/video_reader.hpp"
#include "support/test_support.hpp"

using timclr::test::opencv_doc_video;
using timclr::test::run_command;
using timclr::test::ScratchDir;
using timclr::video::DecoderOptions;
using timclr::video::VideoReader;

namespace {

// Fixture videos made by the ffmpeg CLI from its lavfi test source, once for the whole suite.
class VideoFixtures : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new ScratchDir("video-reader");
    const std::map<std::string, std::string> recipes = {
        // mpeg4 in AVI without B-frames, keyframe every 12 frames.
        {"mpeg4_nob.avi", "testsrc2=size=320x240:rate=30 -frames:v 90 -c:v mpeg4 -g 12 -bf 0"},
        // libx264 with B-frames (reordered timestamps) in Matroska and MP4 (edit list).
        {"x264_b.mkv", "testsrc2=size=320x240:rate=30 -frames:v 90 -c:v libx264 -g 12 -bf 3"},
        {"x264_b.mp4", "testsrc2=size=320x240:rate=30 -frames:v 90 -c:v libx264 -g 12 -bf 3"},
        // mpeg4 with B-frames and an odd size (4:2:0 chroma planes rounded up).
        {"mpeg4_b_odd.mkv", "testsrc=size=321x241:rate=30 -frames:v 60 -c:v mpeg4 -g 10 -bf 2"},
        // A short full-HD clip like NTU's RGB stream.
        {"hd.mp4", "testsrc2=size=1920x1080:rate=30 -frames:v 20 -c:v libx264 -preset ultrafast -g 8 -bf 2"},
    };
    for (const auto& [name, recipe] : recipes) {
      const auto r = run_command("ffmpeg -v error -y -f lavfi -i " + recipe + " " + (*dir_ / name).string());
      ASSERT_EQ(r.status, 0) << r.output;
    }
    // Damaged payload: three runs of junk bytes inside the AVI's packets (the decoder conceals the macroblocks).
    std::ifstream in((*dir_ / "mpeg4_nob.avi").string(), std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (double at : {0.3, 0.5, 0.7})
      for (std::size_t i = 0; i < 200; ++i) bytes[static_cast<std::size_t>(at * bytes.size()) + i] = char(i * 37 + 11);
    std::ofstream((*dir_ / "damaged.avi").string(), std::ios::binary) << bytes;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string video(const std::string& name) { return (*dir_ / name).string(); }
  static ScratchDir* dir_;
};
ScratchDir* VideoFixtures::dir_ = nullptr;

// Frames `indices` as ffmpeg decodes, selects (and optionally scales) them, one string of RGB24 bytes each.
std::vector<std::string> ffmpeg_frames(const std::string& video, const std::vector<long>& indices, int width,
                                       int height, const std::string& scratch, const std::string& input_options = "") {
  std::string select;
  for (long n : indices) select += (select.empty() ? "" : "+") + ("eq(n\\," + std::to_string(n) + ")");
  std::string filter = "select='" + select + "'";
  if (width > 0) filter += ",scale=" + std::to_string(width) + ":" + std::to_string(height);
  const std::string raw = scratch + "/reference.rgb";
  const auto r = run_command("ffmpeg -v error -y " + input_options + " -i " + video + " -vf \"" + filter +
                             "\" -vsync 0 -pix_fmt rgb24 -f rawvideo " + raw);
  EXPECT_EQ(r.status, 0) << r.output;
  std::ifstream in(raw, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::string> frames;
  if (indices.empty() || bytes.size() % indices.size() != 0) return frames;
  const std::size_t frame_bytes = bytes.size() / indices.size();
  for (std::size_t i = 0; i < indices.size(); ++i) frames.push_back(bytes.substr(i * frame_bytes, frame_bytes));
  return frames;
}

std::string bytes_of(const cv::Mat& rgb) {
  std::string out;
  for (int y = 0; y < rgb.rows; ++y) out.append(rgb.ptr<char>(y), rgb.cols * 3);
  return out;
}

int max_abs_difference(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return 256;
  int worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    worst = std::max(worst, std::abs(int(static_cast<unsigned char>(a[i])) - int(static_cast<unsigned char>(b[i]))));
  return worst;
}

// First, last and a spread in between, including frames just before and after keyframes.
std::vector<long> probe_indices(long frames) {
  std::vector<long> out = {0, 1};
  for (long n : {frames / 7, frames / 3, frames / 2, frames / 2 + 1, 2 * frames / 3, frames - 2, frames - 1})
    if (n > out.back() && n < frames) out.push_back(n);
  return out;
}

// Compares read_frames (one sequential pass) and read_frame (random access, in reverse order) against ffmpeg.
void expect_matches_ffmpeg(const std::string& video, DecoderOptions options, const std::string& scratch,
                           bool clean_timestamps = true, const std::string& reference_input_options = "") {
  VideoReader frames_counter(video, options);
  const long count = frames_counter.count_frames();
  ASSERT_GT(count, 2) << video;
  const auto indices = probe_indices(count);
  const auto reference = ffmpeg_frames(video, indices, options.width, options.height, scratch, reference_input_options);
  ASSERT_EQ(reference.size(), indices.size()) << video;

  VideoReader sequential(video, options);
  std::map<long, std::string> got;
  const auto delivered = sequential.read_frames(indices, [&](long n, const cv::Mat& rgb) {
    EXPECT_EQ(rgb.type(), CV_8UC3);
    got[n] = bytes_of(rgb);
  });
  EXPECT_EQ(delivered, indices) << video;
  VideoReader random(video, options);
  const bool verified = random.info().index_verified;
  for (std::size_t i = indices.size(); i-- > 0;) {
    const long n = indices[i];
    EXPECT_EQ(max_abs_difference(got[n], reference[i]), 0) << video << " frame " << n << " (read_frames)";
    EXPECT_EQ(max_abs_difference(bytes_of(random.read_frame(n)), reference[i]), 0)
        << video << " frame " << n << " (read_frame)";
  }
  // With clean timestamps random access went by keyframe seeks and none missed (a miss would restart from
  // frame 0 and distrust the timestamps from then on); without them it never seeks.
  EXPECT_EQ(verified, clean_timestamps) << video;
  EXPECT_EQ(random.stats().seeks > 0, clean_timestamps) << video;
  EXPECT_EQ(random.info().index_verified, clean_timestamps) << video;
}

}  // namespace

TEST_F(VideoFixtures, Mpeg4AviWithoutBFramesMatchesFfmpegByteForByte) {
  expect_matches_ffmpeg(video("mpeg4_nob.avi"), {}, dir_->path().string());
}

TEST_F(VideoFixtures, X264MatroskaWithBFramesMatchesFfmpegByteForByte) {
  expect_matches_ffmpeg(video("x264_b.mkv"), {}, dir_->path().string());
}

TEST_F(VideoFixtures, X264Mp4WithBFramesMatchesFfmpegByteForByte) {
  expect_matches_ffmpeg(video("x264_b.mp4"), {}, dir_->path().string());
}

TEST_F(VideoFixtures, OddSizeWithBFramesMatchesFfmpegByteForByte) {
  expect_matches_ffmpeg(video("mpeg4_b_odd.mkv"), {}, dir_->path().string());
}

TEST_F(VideoFixtures, FullHdMatchesFfmpegByteForByte) {
  expect_matches_ffmpeg(video("hd.mp4"), {}, dir_->path().string());
}

TEST_F(VideoFixtures, FrameThreadedDecodeMatchesFfmpegByteForByte) {
  DecoderOptions threaded;
  threaded.threads = 4;
  expect_matches_ffmpeg(video("x264_b.mkv"), threaded, dir_->path().string());
}

TEST_F(VideoFixtures, DownscaledFullHdMatchesFfmpegScaleFilterByteForByte) {
  DecoderOptions small;
  small.width = 320;
  small.height = 180;
  expect_matches_ffmpeg(video("hd.mp4"), small, dir_->path().string());
}

TEST_F(VideoFixtures, UpscaledOddSizeMatchesFfmpegScaleFilterByteForByte) {
  DecoderOptions large;
  large.width = 640;
  large.height = 482;
  expect_matches_ffmpeg(video("mpeg4_b_odd.mkv"), large, dir_->path().string());
}

// Error concealment of a damaged stream is deterministic only without frame threads (ffmpeg's own default-threads
// output of this file varies from run to run), so the reference decodes with -threads 1 like the reader does.
TEST_F(VideoFixtures, DamagedPayloadIsConcealedExactlyLikeSingleThreadedFfmpeg) {
  expect_matches_ffmpeg(video("damaged.avi"), {}, dir_->path().string(), true, "-threads 1");
}

TEST(VideoReader, BrokenTimestampsMegamindBugyMatchesFfmpegByteForByte) {
  const std::string bugy = opencv_doc_video("Megamind_bugy.avi");
  if (bugy.empty()) GTEST_SKIP() << "opencv-doc not installed";
  ScratchDir scratch("bugy");
  expect_matches_ffmpeg(bugy, {}, scratch.path().string(), /*clean_timestamps=*/false);
}

TEST(VideoReader, VtestAviMatchesFfmpegByteForByte) {
  const std::string vtest = opencv_doc_video("vtest.avi");
  if (vtest.empty()) GTEST_SKIP() << "opencv-doc not installed";
  ScratchDir scratch("vtest");
  expect_matches_ffmpeg(vtest, {}, scratch.path().string());
}

TEST(VideoReader, VtestAviScaledMatchesFfmpegScaleFilterByteForByte) {
  const std::string vtest = opencv_doc_video("vtest.avi");
  if (vtest.empty()) GTEST_SKIP() << "opencv-doc not installed";
  ScratchDir scratch("vtest-scaled");
  DecoderOptions options;
  options.width = 224;
  options.height = 168;
  expect_matches_ffmpeg(vtest, options, scratch.path().string());
}
