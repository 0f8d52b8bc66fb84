// The synthetic NTU RGB+D generator writes the release layout of schemas/source-formats.md, with the planted defects.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include <opencv2/imgcodecs.hpp>

#include "libdata/core/files.hpp"
#include "libdata/ntu/sample_id.hpp"
#include "libdata/ntu/skeleton.hpp"
#include "libdata/synth/ntu_synth.hpp"
#include "support/ntu_fixture.hpp"
#include "support/test_support.hpp"

namespace fs = std::filesystem;
using namespace timclr;

namespace {

nlohmann::json truth(const fs::path& root) { return read_json(root / "synth_truth.json"); }

const nlohmann::json& sample_with(const nlohmann::json& t, const std::string& defect) {
  for (const auto& s : t["samples"])
    if (std::find(s["defects"].begin(), s["defects"].end(), defect) != s["defects"].end()) return s;
  ADD_FAILURE() << "no sample carries " << defect;
  return t["samples"][0];
}

}  // namespace

TEST(SynthNtu, FileNamesFollowTheReleaseLayout) {
  const fs::path root = test::ntu_fixture(test::small_ntu_options());
  int videos = 0;
  for (const auto& f : fs::directory_iterator(root / "nturgb+d_rgb")) {
    const std::string name = f.path().filename().string();
    ASSERT_EQ(name.size(), 28u) << name;
    EXPECT_EQ(name.substr(20), "_rgb.avi");
    EXPECT_TRUE(ntu::SampleId::parse(name.substr(0, 20))) << name;
    ++videos;
  }
  EXPECT_EQ(videos, 8);
  for (const auto& d : fs::directory_iterator(root / "nturgb+d_depth_masked")) {
    EXPECT_TRUE(ntu::SampleId::parse(d.path().filename().string()));
    EXPECT_TRUE(fs::exists(d.path() / "MDepth-00000001.png")) << d.path();
  }
}

TEST(SynthNtu, FfprobeReadsTheAskedSizeAndFrameCount) {
  const fs::path root = test::ntu_fixture(test::small_ntu_options());
  const auto t = truth(root);
  const auto& clean = t["samples"][0];
  const std::string video = (root / "nturgb+d_rgb" / (clean["id"].get<std::string>() + "_rgb.avi")).string();
  const auto r = test::run_command(
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
      "stream=width,height,nb_read_frames -of csv=p=0 '" +
      video + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output, "160,90,60\n");
}

TEST(SynthNtu, DepthFramesAre16BitKinectSizeMillimetres) {
  const fs::path root = test::ntu_fixture(test::small_ntu_options());
  const std::string id = truth(root)["samples"][0]["id"];
  const cv::Mat d =
      cv::imread((root / "nturgb+d_depth_masked" / id / "MDepth-00000030.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(d.empty());
  EXPECT_EQ(d.type(), CV_16UC1);
  EXPECT_EQ(d.size(), cv::Size(512, 424));
  double lo, hi;
  cv::minMaxLoc(d, &lo, &hi);
  EXPECT_EQ(lo, 0.0);     // masked: background has no reading
  EXPECT_GT(hi, 2000.0);  // figures stand 2.4-4 m away
  EXPECT_LT(hi, 4500.0);
  EXPECT_GT(cv::countNonZero(d), 1000);  // a figure is there
}

TEST(SynthNtu, SkeletonsParseBackAndAgreeWithTheKnownMap) {
  const fs::path root = test::ntu_fixture(test::small_ntu_options());
  const auto t = truth(root);
  const std::string id = t["samples"][0]["id"];
  const auto text = read_file(root / "nturgb+d_skeletons" / (id + ".skeleton"));
  const auto seq = ntu::parse_skeleton(text, id);
  ASSERT_EQ(seq.frames.size(), 60u);
  EXPECT_EQ(ntu::format_skeleton(seq), text);  // the writer and the parser are inverse
  const auto m = t["depth_to_color"][id.substr(0, 8)];
  std::vector<double> errors;
  for (const auto& j : seq.frames[10].bodies.at(0).joints) {
    ASSERT_EQ(j.color_x == j.color_x, true);
    const double cx = m[0][0].get<double>() * j.depth_x + m[0][1].get<double>() * j.depth_y + m[0][2].get<double>();
    const double cy = m[1][0].get<double>() * j.depth_x + m[1][1].get<double>() * j.depth_y + m[1][2].get<double>();
    errors.push_back(std::hypot(cx - j.color_x, cy - j.color_y));
  }
  std::nth_element(errors.begin(), errors.begin() + 12, errors.end());
  EXPECT_LT(errors[12], 2.0);  // median joint: only the simulated sensor jitter
}

TEST(SynthNtu, EveryPlantedDefectIsPresent) {
  const fs::path root = test::ntu_fixture(test::small_ntu_options());
  const auto t = truth(root);
  const std::string missing = sample_with(t, synth::planted::kMissingSkeleton)["id"];
  EXPECT_FALSE(fs::exists(root / "nturgb+d_skeletons" / (missing + ".skeleton")));
  EXPECT_NE(read_file(root / "NTU_RGBD120_samples_with_missing_skeletons.txt").find(missing), std::string::npos);

  const std::string empty = sample_with(t, synth::planted::kEmptySkeletonFrames)["id"];
  const auto seq = ntu::read_skeleton(root / "nturgb+d_skeletons" / (empty + ".skeleton"));
  EXPECT_TRUE(seq.frames[3].bodies[0].is_empty());
  EXPECT_TRUE(std::isnan(seq.frames[5].bodies[0].joints[0].x));

  const std::string many = sample_with(t, synth::planted::kManyBodies)["id"];
  EXPECT_GT(ntu::read_skeleton(root / "nturgb+d_skeletons" / (many + ".skeleton")).frames[11].bodies.size(), 2u);

  const auto& mismatch = sample_with(t, synth::planted::kCountMismatch);
  EXPECT_NE(mismatch["rgb_frames"], mismatch["depth_frames"]);
  const std::string mid = mismatch["id"];
  EXPECT_FALSE(fs::exists(root / "nturgb+d_depth_masked" / mid / "MDepth-00000060.png"));
  EXPECT_EQ(ntu::read_skeleton_frame_count(root / "nturgb+d_skeletons" / (mid + ".skeleton")), 58);

  const std::string gap = sample_with(t, synth::planted::kMissingDepthFrame)["id"];
  EXPECT_FALSE(fs::exists(root / "nturgb+d_depth_masked" / gap / "MDepth-00000031.png"));
  EXPECT_TRUE(fs::exists(root / "nturgb+d_depth_masked" / gap / "MDepth-00000032.png"));

  const std::string garbage = sample_with(t, synth::planted::kUnreadableVideo)["id"];
  EXPECT_NE(
      test::run_command("ffprobe -v error '" + (root / "nturgb+d_rgb" / (garbage + "_rgb.avi")).string() + "'").status,
      0);

  const std::string cut = sample_with(t, synth::planted::kTruncatedVideo)["id"];
  const auto r = test::run_command(
      "ffprobe -v error -count_packets -select_streams v:0 -show_entries stream=nb_read_packets "
      "-of csv=p=0 '" +
      (root / "nturgb+d_rgb" / (cut + "_rgb.avi")).string() + "'");
  EXPECT_LT(std::atoi(r.output.c_str()), 60) << r.output;
}

TEST(SynthNtu, SameSeedSameBytesAndTwoPersonActionsHaveTwoFigures) {
  auto o = test::small_ntu_options(true);
  o.samples = 3;
  o.ids.resize(3);
  const fs::path a = test::ntu_fixture(o);
  test::ScratchDir scratch("synth-repeat");
  o.out = scratch / "b";
  o.threads = 1;
  const auto result = synth::generate_ntu(o);
  for (const auto& s : result.samples) {
    const std::string id = s.id.str();
    EXPECT_EQ(file_digest(a / "nturgb+d_rgb" / (id + "_rgb.avi")),
              file_digest(o.out / "nturgb+d_rgb" / (id + "_rgb.avi")));
    EXPECT_EQ(s.figures, (s.id.action >= 50 && s.id.action <= 60) ? 2 : 1) << id;
  }
}

TEST(SynthNtu, BadOptionsAreClearErrors) {
  test::ScratchDir scratch("synth-bad");
  auto r = test::run_timclr("synth ntu --out " + (scratch / "x").string() + " --size 161x90");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("even"), std::string::npos) << r.output;
  r = test::run_timclr("synth ntu --out " + (scratch / "x").string() + " --defects no-such-defect");
  EXPECT_NE(r.output.find("unknown defect 'no-such-defect'"), std::string::npos) << r.output;
  r = test::run_timclr("synth ntu --samples 3");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("--out"), std::string::npos) << r.output;
}

TEST(SynthNtu, DefectsAllAtTheDefaultSampleCountWritesEnoughSamplesAndSaysSo) {
  test::ScratchDir scratch("synth-cli");
  const auto r = test::run_timclr("synth ntu --out " + (scratch / "x").string() +
                                  " --frames 12 --size 64x48 --defects all --threads 2");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("writing 8 samples instead of the default 6"), std::string::npos) << r.output;
  EXPECT_EQ(read_json(scratch / "x/synth_truth.json")["samples"].size(), 8u);
}

TEST(SynthNtu, DefectsAllWithTooFewExplicitSamplesIsStillAnError) {
  test::ScratchDir scratch("synth-cli");
  const auto r = test::run_timclr("synth ntu --out " + (scratch / "x").string() +
                                  " --samples 6 --frames 12 --size 64x48 --defects all");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("7 defects need at least 8 samples"), std::string::npos) << r.output;
}
