// RGB-D sequences of any layout (sequences/sequence_catalog.hpp): globs, frame pairing, TUM
// timestamps, registration, and the CLI from `synth sequences` through `sequences index` to a
// pair cache, with every way of having nothing usable named and ending in status 1.
#include <gtest/gtest.h>

#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/glob.hpp"
#include "libdata/rgbd/sequence_frames.hpp"
#include "libdata/sequences/sequence_catalog.hpp"
#include "libdata/sequences/sequence_index.hpp"
#include "libdata/shards/shard_reader.hpp"
#include "support/test_support.hpp"

namespace fs = std::filesystem;
namespace sq = timclr::sequences;
using timclr::test::exits_saying;
using timclr::test::run_timclr;
using timclr::test::ScratchDir;

namespace {

void write_depth(const fs::path& p, cv::Size size, std::uint16_t value) {
  fs::create_directories(p.parent_path());
  ASSERT_TRUE(cv::imwrite(p.string(), cv::Mat(size, CV_16UC1, cv::Scalar(value))));
}

void write_rgb(const fs::path& p, cv::Size size) {
  fs::create_directories(p.parent_path());
  ASSERT_TRUE(cv::imwrite(p.string(), cv::Mat(size, CV_8UC3, cv::Scalar(10, 20, 30))));
}

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

}  // namespace

TEST(Sequences, GlobsTakeBracesAndKeepStarsInsideOneFolder) {
  EXPECT_TRUE(timclr::glob_match("rgb/*.{png,jpg}", "rgb/frame_1.jpg"));
  EXPECT_TRUE(timclr::glob_match("rgb/*.{png,jpg}", "rgb/frame_1.png"));
  EXPECT_FALSE(timclr::glob_match("rgb/*.{png,jpg}", "rgb/frame_1.bmp"));
  EXPECT_FALSE(timclr::glob_match("*.png", "a/b.png"));
  EXPECT_TRUE(timclr::glob_match("*.png", "a/b.png", /*slashes=*/true));
  EXPECT_TRUE(timclr::glob_match("{a,b{c,d}}x", "bdx"));
}

TEST(Sequences, SampleKeysFitTheShardsTwentyBytesAndStayDistinct) {
  EXPECT_EQ(sq::sample_key("room01_take1"), "room01_take1");
  const auto a = sq::sample_key("robot/corridor/2026-12-01-run-0001");
  const auto b = sq::sample_key("robot/corridor/2026-12-01-run-0002");
  EXPECT_EQ(a.size(), 20u);
  EXPECT_NE(a, b);
  EXPECT_EQ(a.substr(0, 12), "robot/corri~");
}

TEST(Sequences, FramesPairByTheNumberInTheirNamesAndMissingDepthIsNoted) {
  ScratchDir dir("seq-frames");
  const cv::Size rgb(64, 36), depth(32, 18);
  for (int f : {1, 2, 3, 9, 10, 11}) write_rgb(dir / ("walk/rgb/f_" + std::to_string(f) + ".png"), rgb);
  for (int f : {1, 2, 9, 10, 11}) write_depth(dir / ("walk/depth/d_" + std::to_string(f) + ".png"), depth, 1000);
  sq::IndexOptions o;
  o.root = dir.path();
  o.registered = true;
  const auto c = sq::index_sequences(o);
  ASSERT_EQ(c.sequences.size(), 1u);
  const auto& s = c.sequences[0];
  EXPECT_EQ(s.name, "walk");
  ASSERT_EQ(s.frames, 5);
  EXPECT_EQ(s.rgb_frames[2], "walk/rgb/f_9.png");  // natural order: 9 before 10
  EXPECT_EQ(s.depth_frames[2], "walk/depth/d_9.png");
  EXPECT_EQ(s.depth_size, depth);
  ASSERT_EQ(s.notes.size(), 2u);
  EXPECT_NE(s.notes[0].find("6 RGB and 5 depth frames, 5 paired by the number in their names"), std::string::npos);
  // The depth is smaller than the RGB: said once, with its factor.
  EXPECT_EQ(s.notes[1], "depth 32x18 is resized x2 (nearest neighbour) onto the RGB's 64x36 grid");
  // Registered depth at half the RGB's resolution lands on the RGB grid, scaled to millimetres.
  auto scaled = c;
  scaled.depth_scale_mm = 0.2;
  const cv::Mat mm = timclr::rgbd::depth_on_rgb_grid(scaled, s, 0, {64, 36});
  EXPECT_EQ(mm.size(), cv::Size(64, 36));
  EXPECT_EQ(mm.at<std::uint16_t>(20, 40), 200);
}

TEST(Sequences, TumStampsAssociateClosestFirstWithinTheLimit) {
  ScratchDir dir("seq-tum");
  const cv::Size size(40, 30);
  std::ofstream rgb(dir / "rgb.txt"), depth(dir / "depth.txt");
  rgb << "# color images\n# timestamp filename\n";
  depth << "# depth maps\n";
  const double t[] = {10.000, 10.033, 10.066, 10.100};
  const double d[] = {10.004, 10.030, 10.140};  // 10.066 has none within 0.02 s; 10.100 none either
  for (int i = 0; i < 4; ++i) {
    rgb << t[i] << " rgb/" << i << ".png\n";
    write_rgb(dir / ("rgb/" + std::to_string(i) + ".png"), size);
  }
  for (int i = 0; i < 3; ++i) {
    depth << d[i] << " depth/" << i << ".png\n";
    write_depth(dir / ("depth/" + std::to_string(i) + ".png"), size, 5000);
  }
  rgb.close();
  depth.close();
  sq::IndexOptions o;
  o.root = dir.path();
  o.layout = "tum";
  const auto c = sq::index_sequences(o);
  ASSERT_EQ(c.sequences.size(), 1u);
  EXPECT_DOUBLE_EQ(c.depth_scale_mm, 0.2);
  EXPECT_EQ(c.registration.kind, "registered");
  const auto& s = c.sequences[0];
  ASSERT_EQ(s.frames, 2);
  EXPECT_EQ(s.depth_frames[0], "depth/0.png");
  EXPECT_EQ(s.depth_frames[1], "depth/1.png");
  EXPECT_DOUBLE_EQ(s.times[1], 10.033);
  EXPECT_EQ(timclr::rgbd::depth_on_rgb_grid(c, s, 0, size).at<std::uint16_t>(5, 5), 1000);  // 5000 units = 1 m
}

TEST(Sequences, IntrinsicsGiveTheMapOfTwoPinholeCameras) {
  ScratchDir dir("seq-intrinsics");
  write_rgb(dir / "a/rgb/1.png", {80, 60});
  write_depth(dir / "a/depth/1.png", {40, 40}, 1500);
  timclr::write_file_atomic(dir / "k.json", R"({"rgb": {"fx": 100, "fy": 100, "cx": 40, "cy": 30},
                                               "depth": {"fx": 50, "fy": 50, "cx": 20, "cy": 20}})");
  sq::IndexOptions o;
  o.root = dir.path();
  o.intrinsics_file = dir / "k.json";
  const auto c = sq::index_sequences(o);
  ASSERT_EQ(c.sequences.size(), 1u);
  EXPECT_EQ(c.registration.kind, "affine");
  EXPECT_DOUBLE_EQ(c.registration.affine(0, 0), 2.0);
  EXPECT_DOUBLE_EQ(c.registration.affine(0, 2), 0.0);    // 40 - 2 * 20
  EXPECT_DOUBLE_EQ(c.registration.affine(1, 2), -10.0);  // 30 - 2 * 20
  // A registered layout with another aspect ratio is refused, naming both sizes.
  sq::IndexOptions r = o;
  r.intrinsics_file.clear();
  r.registered = true;
  const auto refused = sq::index_sequences(r);
  ASSERT_TRUE(refused.sequences.empty());
  ASSERT_EQ(refused.skipped.size(), 1u);
  EXPECT_NE(refused.skipped[0].reason.find("depth is 40x40 and RGB 80x60: not the same aspect"), std::string::npos);
}

TEST(Sequences, TheCatalogRoundTripsThroughItsJson) {
  ScratchDir dir("seq-json");
  write_rgb(dir / "s/rgb/1.png", {32, 32});
  write_depth(dir / "s/depth/1.png", {32, 32}, 1);
  sq::IndexOptions o;
  o.root = dir.path();
  o.registered = true;
  const auto c = sq::index_sequences(o);
  const auto back = sq::SequenceCatalog::from_json(c.to_json());
  EXPECT_EQ(back.to_json(), c.to_json());
  EXPECT_NE(timclr::test::data_error_of([] {
              sq::SequenceCatalog::from_json({{"format", "x"}}, "f.json");
            }).find("f.json: not a sequence catalog"),
            std::string::npos);
  // Integer fields are checked before they are converted: a number too large for 64 bits is
  // parsed as a double (found by fuzz_json_files under UBSan: float-to-integer overflow).
  auto broken = c.to_json();
  broken["sequences"][0]["frames"] = nlohmann::json::parse("124444444444444444444");
  EXPECT_NE(timclr::test::data_error_of([&] {
              sq::SequenceCatalog::from_json(broken, "f.json");
            }).find("f.json: $.sequences['s'].frames: must be an integer in [1, "),
            std::string::npos);
  broken = c.to_json();
  broken["sequences"][0]["rgb_size"][1] = 32.5;
  EXPECT_NE(timclr::test::data_error_of([&] {
              sq::SequenceCatalog::from_json(broken, "f.json");
            }).find("$.sequences['s'].rgb_size[1]: must be an integer"),
            std::string::npos);
  broken = c.to_json();
  broken["sequences"][0]["depth_size"] = {32};
  EXPECT_NE(timclr::test::data_error_of([&] {
              sq::SequenceCatalog::from_json(broken, "f.json");
            }).find("$.sequences['s'].depth_size: must be [width, height]"),
            std::string::npos);
}

TEST(SequencesCli, EachLayoutBuildsACacheOfTheSequencesNames) {
  ScratchDir dir("seq-cli");
  for (const std::string layout : {"frames", "video", "tum"}) {
    const auto root = dir / layout, cache = dir / (layout + "-cache"), catalog = dir / (layout + ".json");
    ASSERT_TRUE(exits_saying(run_timclr("synth sequences --out " + quoted(root) + " --layout " + layout +
                                        " --sequences 2 --frames 30 --size 96x54 --depth-size 48x27"),
                             0, {"wrote 2 sequences"}));
    const std::string flags = layout == "tum" ? "" : " --registered";
    ASSERT_TRUE(exits_saying(run_timclr("sequences index --root " + quoted(root) + " --layout " + layout + flags +
                                        " --out " + quoted(catalog)),
                             0, {"room01_take1: ", "2 sequences", "wrote "}));
    ASSERT_TRUE(exits_saying(run_timclr("pairs build --sequences " + quoted(catalog) + " --out " + quoted(cache) +
                                        " --size 32 --delta-t 10 --pairs-per-video 3"),
                             0, {"6 pairs of 6 planned"}));
    timclr::shards::ShardReader reader(cache);
    ASSERT_EQ(reader.size(), 6u);
    EXPECT_EQ(reader.meta(0).sample, "room01_take1");
    EXPECT_EQ(reader.meta(0).t2 - reader.meta(0).t1, 10);
    EXPECT_TRUE(exits_saying(run_timclr("shards verify " + quoted(cache)), 0, {"ok"}));
  }
}

TEST(SequencesCli, TimestampedSequencesTakeDeltaTInSeconds) {
  ScratchDir dir("seq-seconds");
  ASSERT_EQ(run_timclr("synth sequences --out " + quoted(dir / "t") +
                       " --layout tum --sequences 2 --frames 40 --size " + "64x48")
                .status,
            0);
  ASSERT_EQ(run_timclr("sequences index --root " + quoted(dir / "t") + " --layout tum --out " + quoted(dir / "t.json"))
                .status,
            0);
  // 38 of 40 frames kept (frames 7 and 27 have no depth), over 39/30 s: 37 / 1.3 = 28.46 frames/s; 0.5 s is 14 frames.
  ASSERT_TRUE(
      exits_saying(run_timclr("pairs build --sequences " + quoted(dir / "t.json") + " --out " + quoted(dir / "c") +
                              " --size 32 --delta-t-seconds 0.5 --pairs-per-video 2"),
                   0, {"delta-t: 0.5 s = 14 frames at the sequences' median 28.46 frames/s", "4 pairs of 4 planned"}));
  timclr::shards::ShardReader reader(dir / "c");
  EXPECT_EQ(reader.meta(0).t2 - reader.meta(0).t1, 14);
  // Frames without stamps cannot take seconds.
  ASSERT_EQ(run_timclr("synth sequences --out " + quoted(dir / "f") + " --sequences 1 --frames 20 --size 64x36").status,
            0);
  ASSERT_EQ(run_timclr("sequences index --root " + quoted(dir / "f") + " --registered --out " + quoted(dir / "f.json"))
                .status,
            0);
  EXPECT_TRUE(exits_saying(run_timclr("pairs build --sequences " + quoted(dir / "f.json") + " --out " +
                                      quoted(dir / "c2") + " --size 32 --delta-t-seconds 0.5"),
                           1, {"needs timestamped sequences", "give --delta-t in frames"}));
}

TEST(SequencesCli, NothingUsableEndsWithStatusOneAndTheReasons) {
  ScratchDir dir("seq-none");
  fs::create_directories(dir / "empty");
  // No registration said: the index names the three ways.
  EXPECT_TRUE(exits_saying(run_timclr("sequences index --root " + quoted(dir / "empty")), 1,
                           {"--registered", "--registration FILE", "--intrinsics FILE"}));
  EXPECT_TRUE(exits_saying(
      run_timclr("sequences index --root " + quoted(dir / "empty") + " --registered --out " + quoted(dir / "x.json")),
      1, {"no usable sequence"}));
  EXPECT_FALSE(fs::exists(dir / "x.json"));
  // A video without depth frames is skipped, naming the glob it tried.
  ASSERT_EQ(run_timclr("synth sequences --out " + quoted(dir / "v") + " --layout video --sequences 1 --frames 12 " +
                       "--size 64x36")
                .status,
            0);
  fs::remove_all(dir / "v" / "room01_take1_depth");
  EXPECT_TRUE(exits_saying(run_timclr("sequences index --root " + quoted(dir / "v") + " --layout video --registered"),
                           1, {"skipped room01_take1_rgb.avi: no depth frames match 'room01_take1_depth/*.png'"}));
  // Sequences shorter than delta-t + 1: the build says the cache holds no pair, status 1.
  ASSERT_EQ(run_timclr("synth sequences --out " + quoted(dir / "f") + " --sequences 1 --frames 12 --size 64x36").status,
            0);
  ASSERT_EQ(run_timclr("sequences index --root " + quoted(dir / "f") + " --registered --out " + quoted(dir / "f.json"))
                .status,
            0);
  EXPECT_TRUE(exits_saying(run_timclr("pairs build --sequences " + quoted(dir / "f.json") + " --out " +
                                      quoted(dir / "c") + " --size 32 --delta-t 50"),
                           1, {"holds no pair", "delta-t + 1 = 51"}));
}

TEST(NtuIndexCli, OwnVideosInTheNtuLayoutAreNamedNotLostAndNothingUsableIsAnError) {
  ScratchDir dir("ntu-own");
  ASSERT_EQ(run_timclr("synth sequences --out " + quoted(dir / "v") + " --layout video --sequences 1 --frames 8 " +
                       "--size 64x36")
                .status,
            0);
  fs::create_directories(dir / "root" / "nturgb+d_rgb");
  fs::copy_file(dir / "v" / "room01_take1_rgb.avi", dir / "root" / "nturgb+d_rgb" / "kitchen_01_rgb.avi");
  EXPECT_TRUE(exits_saying(run_timclr("ntu index --root " + quoted(dir / "root") + " --out " + quoted(dir / "c.json")),
                           1,
                           {"ignored 1 files whose names are not NTU sample ids", "nturgb+d_rgb/kitchen_01_rgb.avi",
                            "timclr sequences index", "no usable sample"}));
}

TEST(NtuIndexCli, DepthRegisteredToTheRgbIsRefusedWithItsReason) {
  ScratchDir dir("ntu-registered");
  ASSERT_EQ(run_timclr("synth ntu --out " + quoted(dir / "root") + " --samples 2 --frames 8 --size 320x180").status, 0);
  // Depth already on a 640x360 RGB grid under NTU's names: not NTU's 512x424 maps.
  for (const auto& d : fs::directory_iterator(dir / "root" / "nturgb+d_depth_masked"))
    for (const auto& f : fs::directory_iterator(d.path())) write_depth(f.path(), {640, 360}, 1200);
  EXPECT_TRUE(exits_saying(run_timclr("ntu index --root " + quoted(dir / "root") + " --out " + quoted(dir / "c.json")),
                           1,
                           {"unreadable-depth", "unreadable-depth, first: ", "is 640x360, expected 512x424",
                            "sequences index --registered", "no usable sample"}));
}
