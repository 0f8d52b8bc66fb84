// What `synth ntu` renders for TimCLR to learn from (schemas/synth-ntu.md): actions that change the
// pose within Δt = 50 frames, performers who keep their look across setups and cameras, full-room
// depth with the masked release cut from it, three cameras at three yaws, rooms of its own.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "libdata/core/files.hpp"
#include "libdata/core/random.hpp"
#include "libdata/ntu/skeleton.hpp"
#include "libdata/synth/ntu_actions.hpp"
#include "libdata/synth/ntu_room.hpp"
#include "libdata/synth/ntu_scene.hpp"
#include "libdata/synth/ntu_synth.hpp"
#include "libdata/video/video_reader.hpp"
#include "support/test_support.hpp"

namespace fs = std::filesystem;
using namespace timclr;

namespace {

constexpr std::uint64_t kSeed = 3;

// Mean distance (m) of the 25 joints between two poses, each taken relative to its pelvis.
double pose_change(const synth::Pose& a, const synth::Pose& b) {
  double sum = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const cv::Point3d d = (a[k] - a[0]) - (b[k] - b[0]);
    sum += std::sqrt(d.dot(d));
  }
  return sum / static_cast<double>(a.size());
}

fs::path generate(const test::ScratchDir& dir, const std::vector<std::string>& ids, int frames, cv::Size size) {
  synth::NtuSynthOptions o;
  o.out = dir / "root";
  o.frames = frames;
  o.width = size.width, o.height = size.height;
  o.seed = kSeed;
  o.threads = 2;
  for (const auto& id : ids) o.ids.push_back(*ntu::SampleId::parse(id));
  synth::generate_ntu(o);
  return o.out;
}

cv::Mat read_png(const fs::path& p) { return cv::imread(p.string(), cv::IMREAD_UNCHANGED); }

cv::Mat first_frame(const fs::path& root, const std::string& id) {  // RGB
  video::VideoReader reader((root / "nturgb+d_rgb" / (id + "_rgb.avi")).string());
  return reader.read_frame(0);
}

// A 6x6x6 colour histogram of the body's colour pixels (the eroded masked depth mapped through
// the known map), at one brightness (the pixels scaled to a mean of 128: the setups' light differs).
std::vector<double> body_histogram(const fs::path& root, const std::string& id, const nlohmann::json& truth) {
  const cv::Mat rgb = first_frame(root, id),
                masked = read_png(root / "nturgb+d_depth_masked" / id / "MDepth-00000001.png");
  cv::Mat body;
  cv::erode(masked > 0, body, cv::Mat::ones(3, 3, CV_8U));
  const auto m = truth["depth_to_color"][id.substr(0, 8)];
  const double scale = rgb.cols / 1920.0;
  std::vector<cv::Vec3f> pixels;
  for (int y = 0; y < body.rows; ++y)
    for (int x = 0; x < body.cols; ++x) {
      if (!body.at<std::uint8_t>(y, x)) continue;
      const double cx =
          (m[0][0].get<double>() * x + m[0][1].get<double>() * y + m[0][2].get<double>() + 0.5) * scale - 0.5;
      const double cy =
          (m[1][0].get<double>() * x + m[1][1].get<double>() * y + m[1][2].get<double>() + 0.5) * scale - 0.5;
      const int u = cvRound(cx), v = cvRound(cy);
      if (u >= 0 && v >= 0 && u < rgb.cols && v < rgb.rows) pixels.push_back(rgb.at<cv::Vec3b>(v, u));
    }
  double mean = 0;
  for (const auto& p : pixels) mean += (p[0] + p[1] + p[2]) / 3.0;
  mean /= std::max<double>(1.0, static_cast<double>(pixels.size()));
  std::vector<double> h(216, 0.0);
  for (const auto& p : pixels) {
    auto bin = [&](float c) { return std::clamp(static_cast<int>(c * 128 / std::max(mean, 1.0) / (256.0 / 6)), 0, 5); };
    h[static_cast<std::size_t>(bin(p[0]) * 36 + bin(p[1]) * 6 + bin(p[2]))] += 1;
  }
  for (auto& x : h) x /= std::max<double>(1.0, static_cast<double>(pixels.size()));
  return h;
}

double l1(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += std::fabs(a[i] - b[i]);
  return s;
}

// The yaw (degrees) of the shoulder line in the camera's x-z plane, from a skeleton's first frame.
double shoulder_yaw(const fs::path& root, const std::string& id) {
  const auto seq = ntu::read_skeleton(root / "nturgb+d_skeletons" / (id + ".skeleton"));
  const auto& j = seq.frames.at(0).bodies.at(0).joints;
  return std::atan2(j[8].z - j[4].z, j[8].x - j[4].x) * 180 / M_PI;
}

}  // namespace

TEST(SynthNtuRealism, MotionActionsChangeThePoseWithinFiftyFrames) {
  // Every action that is not one of NTU's low-motion ones (reading, typing, shaking the head)
  // changes the pose between frames t and t + 50 of an 80-frame clip, for most performances.
  int actions = 0;
  for (int action = 1; action <= 120; ++action) {
    if (synth::low_motion_action(action)) continue;
    ++actions;
    int moved = 0, asked = 0;
    double largest = 0;
    for (int performer = 1; performer <= 12; ++performer) {
      ntu::SampleId id;
      id.setup = 1 + performer % 17, id.camera = 1, id.performer = performer, id.replication = 1 + performer % 2;
      id.action = action;
      const auto p = synth::plan_action(id, kSeed, 80 / 30.0);
      ASSERT_EQ(synth::action_poses(p, 0).size(), synth::two_person_action(action) ? 2u : 1u) << action;
      const auto look = synth::performer_look(performer, kSeed);
      double best = 0;  // the largest change over the clip's pairs (t, t + 50)
      for (int t = 0; t + 50 < 80; t += 5)
        best = std::max(best, pose_change(synth::body_joints(synth::action_poses(p, t / 30.0)[0], look),
                                          synth::body_joints(synth::action_poses(p, (t + 50) / 30.0)[0], look)));
      largest = std::max(largest, best);
      moved += best > 0.08;
      ++asked;
    }
    EXPECT_GE(moved, asked * 3 / 4) << "A" << action << " (" << synth::motion_name(action) << "): only " << moved
                                    << " of " << asked << " performances move a joint 8 cm on average; largest "
                                    << largest;
  }
  EXPECT_GT(actions, 100);
}

TEST(SynthNtuRealism, EveryActionIsStillAtTheSamePoseOnlyForItsOwnPerformance) {
  // The three cameras film one performance: the plan does not depend on the camera.
  ntu::SampleId a = *ntu::SampleId::parse("S004C001P009R002A043"), b = a;
  b.camera = 3;
  const auto pa = synth::action_poses(synth::plan_action(a, kSeed, 3.0), 1.2),
             pb = synth::action_poses(synth::plan_action(b, kSeed, 3.0), 1.2);
  ASSERT_EQ(pa.size(), pb.size());
  EXPECT_EQ(pa[0].x, pb[0].x);
  EXPECT_EQ(pa[0].body_pitch, pb[0].body_pitch);
  b.replication = 1;
  EXPECT_NE(synth::plan_action(a, kSeed, 3.0).actors[0].yaw, synth::plan_action(b, kSeed, 3.0).actors[0].yaw);
}

TEST(SynthNtuRealism, SamePerformerLooksTheSameAcrossSetupsCamerasAndActions) {
  // Four performers, each in two videos of different setups, cameras and actions.
  const std::vector<std::string> ids = {"S001C001P001R001A023", "S006C003P001R002A006", "S001C001P004R001A023",
                                        "S006C003P004R002A006", "S002C002P013R001A010", "S009C001P013R002A031",
                                        "S002C002P020R001A010", "S009C001P020R002A031"};
  const test::ScratchDir scratch_look("synth-ntu-look");
  const fs::path root = generate(scratch_look, ids, 8, {320, 180});
  const auto truth = read_json(root / "synth_truth.json");
  std::vector<std::vector<double>> h;
  for (const auto& id : ids) h.push_back(body_histogram(root, id, truth));
  double same = 0, other = 0;
  int n_same = 0, n_other = 0, hits = 0;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    std::size_t nearest = i == 0 ? 1 : 0;
    for (std::size_t j = 0; j < ids.size(); ++j) {
      if (i == j) continue;
      const double d = l1(h[i], h[j]);
      if (d < l1(h[i], h[nearest])) nearest = j;
      if (ids[i].substr(8, 4) == ids[j].substr(8, 4))
        same += d, ++n_same;
      else
        other += d, ++n_other;
    }
    hits += ids[nearest].substr(8, 4) == ids[i].substr(8, 4);
  }
  same /= n_same, other /= n_other;
  EXPECT_LT(same, 0.5 * other) << "same performer " << same << ", other performers " << other;
  EXPECT_GE(hits, 7) << "nearest video by the body's colours is the same performer's for " << hits << " of 8";
  // The look itself is a function of the performer alone.
  const auto a = synth::performer_look(13, kSeed), b = synth::performer_look(13, kSeed);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.shirt.base, b.shirt.base);
  EXPECT_NE(synth::performer_look(14, kSeed).height, a.height);
}

TEST(SynthNtuRealism, UnmaskedDepthCoversTheRoomAndTheMaskedReleaseIsCutFromIt) {
  const std::string id = "S005C002P002R001A008";
  const test::ScratchDir scratch_depth("synth-ntu-depth");
  const fs::path root = generate(scratch_depth, {id}, 8, {160, 90});
  const auto truth = read_json(root / "synth_truth.json");
  for (int f : {1, 8}) {
    char name[32];
    std::snprintf(name, sizeof name, "%08d.png", f);
    const cv::Mat full = read_png(root / "nturgb+d_depth" / id / ("Depth-" + std::string(name)));
    const cv::Mat masked = read_png(root / "nturgb+d_depth_masked" / id / ("MDepth-" + std::string(name)));
    ASSERT_EQ(full.type(), CV_16UC1);
    ASSERT_EQ(full.size(), cv::Size(512, 424));
    const double valid = cv::countNonZero(full) / static_cast<double>(full.total());
    EXPECT_GT(valid, 0.85) << "the room is there";
    EXPECT_LT(valid, 1.0) << "with the Kinect's holes";
    const double body = cv::countNonZero(masked) / static_cast<double>(masked.total());
    EXPECT_GT(body, 0.01);
    EXPECT_LT(body, 0.3);
    double lo, hi;
    cv::minMaxLoc(full, &lo, &hi, nullptr, nullptr, full > 0);
    EXPECT_LT(lo, 2500) << "the floor comes near the camera";
    const double subject_mm = 1000 * truth["samples"][0]["subject_distance_m"].get<double>();
    EXPECT_GT(hi, subject_mm + 1000) << "the walls stand behind the performer";
    // Masked = unmasked under the body mask.
    cv::Mat differs = (masked != full) & (masked > 0);
    EXPECT_EQ(cv::countNonZero(differs), 0);
    // The body's surface has depth relief, not one value per part.
    cv::Mat values;
    masked.convertTo(values, CV_32F);
    cv::Scalar mean, sd;
    cv::meanStdDev(values, mean, sd, masked > 0);
    EXPECT_GT(sd[0], 20.0);
  }
  EXPECT_EQ(truth["depth"], "both");
}

TEST(SynthNtuRealism, ThreeCamerasSeeOnePerformanceFromThreeYaws) {
  const std::vector<std::string> ids = {"S007C001P005R001A023", "S007C002P005R001A023", "S007C003P005R001A023"};
  const test::ScratchDir scratch_cameras("synth-ntu-cameras");
  const fs::path root = generate(scratch_cameras, ids, 8, {160, 90});
  const auto truth = read_json(root / "synth_truth.json");
  std::vector<double> yaws, seen;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    yaws.push_back(truth["samples"][i]["camera"]["yaw_deg"].get<double>());
    seen.push_back(shoulder_yaw(root, ids[i]));
  }
  EXPECT_NEAR(yaws[0], -45, 3.01);
  EXPECT_NEAR(yaws[1], 0, 3.01);
  EXPECT_NEAR(yaws[2], 45, 3.01);
  // The subject's shoulder line turns by the cameras' yaw difference (the body is the same).
  for (int i : {0, 1}) {
    double d = seen[i + 1] - seen[i];
    while (d > 180) d -= 360;
    while (d < -180) d += 360;
    EXPECT_NEAR(std::fabs(d), std::fabs(yaws[i + 1] - yaws[i]), 4.0) << ids[i] << " -> " << ids[i + 1];
  }
  // The setup's cameras share its height and distance; another setup has its own.
  const auto a = synth::camera_view(7, 1, kSeed), b = synth::camera_view(7, 3, kSeed),
             c = synth::camera_view(8, 1, kSeed);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.distance, b.distance);
  EXPECT_NE(a.height, c.height);
  std::set<long> heights;
  for (int s = 1; s <= 17; ++s) heights.insert(std::lround(synth::camera_view(s, 2, kSeed).height * 10));
  EXPECT_GE(heights.size(), 8u) << "setups differ in camera height";
}

TEST(SynthNtuRealism, RoomKeysAreDisjointFromSynthPeople) {
  std::set<std::uint64_t> people, ntu;
  for (std::uint64_t seed = 0; seed < 8; ++seed)
    for (int setup = 1; setup <= 32; ++setup) {
      ntu.insert(synth::ntu_room_key(setup, seed));
      for (int camera = 1; camera <= 3; ++camera)
        people.insert(hash_keys(seed, static_cast<std::uint64_t>(setup), static_cast<std::uint64_t>(camera)));
    }
  for (auto k : ntu) EXPECT_EQ(people.count(k), 0u);
  // And a rendered NTU room is not the people set's backdrop of the same setup+camera.
  const std::string id = "S001C001P001R001A010";
  const test::ScratchDir scratch_room("synth-ntu-room");
  const fs::path root = generate(scratch_room, {id}, 8, {320, 180});
  cv::Mat ntu_frame = first_frame(root, id), backdrop = synth::room_background({320, 180}, hash_keys(kSeed, 1, 1));
  cv::Mat diff;
  cv::absdiff(ntu_frame, backdrop, diff);
  EXPECT_GT(cv::mean(diff)[0], 20.0);
}

TEST(SynthNtuRealism, ExplicitIdsAreCheckedAndTheCliTakesThem) {
  test::ScratchDir scratch("synth-ntu-ids");
  auto r = test::run_timclr("synth ntu --out " + (scratch / "x").string() +
                            " --ids S001C001P001R001A008,S001C002P001R001A008 --frames 10 --size 64x48 --depth full");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(scratch / "x/nturgb+d_depth/S001C002P001R001A008/Depth-00000010.png"));
  EXPECT_FALSE(fs::exists(scratch / "x/nturgb+d_depth_masked"));
  r = test::run_timclr("synth ntu --out " + (scratch / "y").string() + " --ids S001C004P001R001A008 --frames 10");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("not an NTU RGB+D sample id"), std::string::npos) << r.output;
  r = test::run_timclr("synth ntu --out " + (scratch / "z").string() + " --ids S001C001 --frames 10");
  EXPECT_NE(r.output.find("--ids: 'S001C001'"), std::string::npos) << r.output;
  r = test::run_timclr("synth ntu --out " + (scratch / "w").string() + " --depth none");
  EXPECT_NE(r.output.find("--depth must be both, masked or full"), std::string::npos) << r.output;
}

TEST(SynthNtuRealism, NtuIndexTakesTheReleaseTheUserAsksFor) {
  test::ScratchDir scratch("synth-ntu-index");
  const test::ScratchDir scratch_index("synth-ntu-index");
  const fs::path root = generate(scratch_index, {"S002C002P003R001A009"}, 8, {64, 48});
  auto r = test::run_timclr("ntu index --root " + root.string() + " --out " + (scratch / "m.json").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(read_file(scratch / "m.json").find("nturgb+d_depth_masked/S002C002P003R001A009"), std::string::npos);
  r = test::run_timclr("ntu index --root " + root.string() + " --depth full --out " + (scratch / "f.json").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string full = read_file(scratch / "f.json");
  EXPECT_NE(full.find("\"nturgb+d_depth/S002C002P003R001A009\""), std::string::npos) << full;
  EXPECT_NE(full.find("Depth-%08d.png"), std::string::npos);
  r = test::run_timclr("ntu index --root " + root.string() + " --depth both --out " + (scratch / "b.json").string());
  EXPECT_EQ(r.status, 1) << r.output;
}
