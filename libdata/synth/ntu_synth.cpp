#include "libdata/synth/ntu_synth.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include <opencv2/imgcodecs.hpp>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/progress_sink.hpp"
#include "libdata/core/random.hpp"
#include "libdata/depth/depth_png.hpp"
#include "libdata/ntu/filter.hpp"
#include "libdata/ntu/skeleton.hpp"
#include "libdata/synth/ntu_actions.hpp"
#include "libdata/synth/ntu_body.hpp"
#include "libdata/synth/ntu_room.hpp"
#include "libdata/synth/ntu_scene.hpp"
#include "libdata/synth/video_encoder.hpp"

namespace timclr::synth {

const std::vector<std::string>& planted::all() {
  static const std::vector<std::string> codes = {kMissingSkeleton,  kEmptySkeletonFrames, kManyBodies,
                                                 kCountMismatch,    kTruncatedVideo,      kUnreadableVideo,
                                                 kMissingDepthFrame};
  return codes;
}

cv::Matx23d synth_depth_to_color(int setup, int camera, std::uint64_t seed) {
  // Around the Kinect v2 geometry (colour fx ~1060 px, depth fx ~365 px, both centred).
  KeyedRandom r(hash_keys(seed, 0x5e7c, static_cast<std::uint64_t>(setup), static_cast<std::uint64_t>(camera)));
  const double s = 2.9 + r.uniform(-0.08, 0.08);
  const double theta = r.uniform(-1.0, 1.0) * M_PI / 180.0;
  const double tx = 960 - s * 256 + r.uniform(-25, 25), ty = 540 - s * 212 + r.uniform(-25, 25);
  return {s * std::cos(theta), -s * std::sin(theta), tx, s * std::sin(theta), s * std::cos(theta), ty};
}

std::vector<ntu::SampleId> synth_sample_ids(int count, std::uint64_t seed, bool ntu120) {
  const int setups = ntu120 ? 32 : 17, actions = ntu120 ? 120 : 60;
  const auto& train = ntu::cross_subject_training_performers(ntu120 ? ntu::Benchmark::kNtu120 : ntu::Benchmark::kNtu60);
  std::vector<int> test;
  for (int p = 1; p <= (ntu120 ? 106 : 40); ++p)
    if (std::find(train.begin(), train.end(), p) == train.end()) test.push_back(p);
  std::vector<ntu::SampleId> ids;
  std::set<std::string> seen;
  for (std::uint64_t k = 0; static_cast<int>(ids.size()) < count; ++k) {  // performance k
    ntu::SampleId id;
    // Four performances (twelve videos) a setup before the next: as in NTU, a camera's room is
    // shared by many videos, so that a background alone does not tell two videos apart.
    id.setup = 1 + static_cast<int>((7 * (k / 4) + seed) % static_cast<std::uint64_t>(setups));
    const auto& part = k % 2 == 0 ? train : test;  // the cross-subject parts alternate
    id.performer = part[static_cast<std::size_t>((7 * (k / 2) + seed) % part.size())];
    id.replication = 1 + static_cast<int>((k / 2) % 2);
    if (k % 5 == 2) {  // a two-person action
      const int pairs = ntu120 ? 26 : 11;
      const int j = static_cast<int>((3 * k + seed) % static_cast<std::uint64_t>(pairs));
      id.action = j < 11 ? 50 + j : 106 + (j - 11);
    } else {
      id.action = 1 + static_cast<int>((11 * k + 3 + seed) % static_cast<std::uint64_t>(actions));
      // A two-person id falls on a single-person action (A050-A060 -> A039-A049, A106-A120 -> A061-A075).
      if (two_person_action(id.action)) id.action = id.action >= 106 ? id.action - 45 : id.action - 11;
    }
    for (int camera = 1; camera <= 3 && static_cast<int>(ids.size()) < count; ++camera) {
      id.camera = camera;
      if (seen.insert(id.str()).second) ids.push_back(id);
    }
  }
  return ids;
}

namespace {

namespace fs = std::filesystem;

// Colour coordinates carry the Kinect's mapping noise: Gaussian jitter (sigma 0.5 px) and 2 %
// gross outliers, so that the registration fit must be robust to reproduce the known map.
cv::Point2d noisy(const cv::Point2d& c, std::uint64_t key) {
  KeyedRandom r(key);
  const double u1 = std::max(r.uniform(), 1e-12), u2 = r.uniform();
  const double g = std::sqrt(-2 * std::log(u1));
  cv::Point2d out = c + 0.5 * cv::Point2d(g * std::cos(2 * M_PI * u2), g * std::sin(2 * M_PI * u2));
  if (r.uniform() < 0.02) out += cv::Point2d(r.uniform(-60, 60), r.uniform(-60, 60));
  return out;
}

// A body of the skeleton file: joints in the Kinect's camera space, their depth-image pixels,
// and their colour pixels through the known map with the sensor's jitter.
ntu::Body skeleton_body(const Pose& room_joints, const NtuRenderer& scene, std::uint64_t body_id, std::uint64_t key) {
  ntu::Body body;
  body.id = body_id;
  body.hand_left_confidence = body.hand_right_confidence = 1;
  body.hand_left_state = body.hand_right_state = 1;
  body.lean_x = 0.05f;
  body.lean_y = 0.02f;
  body.tracking_state = 2;
  body.joints.resize(ntu::kJointCount);
  for (int k = 0; k < ntu::kJointCount; ++k) {
    ntu::Joint& j = body.joints[static_cast<std::size_t>(k)];
    const cv::Point3d p = scene.view().to_camera(room_joints[static_cast<std::size_t>(k)]);
    const cv::Point2d d = scene.camera().project(p);
    const cv::Point2d c = noisy(scene.depth_to_color(d), hash_keys(key, static_cast<std::uint64_t>(k)));
    j.x = static_cast<float>(p.x), j.y = static_cast<float>(p.y), j.z = static_cast<float>(p.z);
    j.depth_x = static_cast<float>(d.x), j.depth_y = static_cast<float>(d.y);
    j.color_x = static_cast<float>(c.x), j.color_y = static_cast<float>(c.y);
    j.orientation_w = 1.0f;
    j.tracking_state = (k == 22 || k == 24) ? 1 : 2;  // thumbs "inferred", as the Kinect often reports
  }
  return body;
}

void plant_skeleton_defects(ntu::SkeletonSequence& seq, const SynthSample& s) {
  auto has = [&](const char* code) { return std::count(s.defects.begin(), s.defects.end(), code) > 0; };
  if (has(planted::kEmptySkeletonFrames) && seq.frames.size() > 6) {
    for (int f : {3, 4})
      for (auto& b : seq.frames[static_cast<std::size_t>(f)].bodies)
        for (auto& j : b.joints) j = ntu::Joint{};
    for (auto& b : seq.frames[5].bodies) b.joints[0].x = std::nanf("");
  }
  if (has(planted::kManyBodies) && seq.frames.size() > 13) {
    for (int f = 10; f <= 12; ++f) {
      auto& bodies = seq.frames[static_cast<std::size_t>(f)].bodies;
      while (bodies.size() < 3) {
        ntu::Body extra = bodies.front();
        extra.id += 1000 + bodies.size();
        bodies.push_back(extra);
      }
    }
  }
}

void damage_video(const fs::path& video, const SynthSample& s) {
  auto has = [&](const char* code) { return std::count(s.defects.begin(), s.defects.end(), code) > 0; };
  if (has(planted::kTruncatedVideo)) fs::resize_file(video, fs::file_size(video) * 45 / 100);
  if (has(planted::kUnreadableVideo)) {
    std::string garbage(4096, '\0');
    KeyedRandom r(hash_string(s.id.str()));
    for (char& c : garbage) c = static_cast<char>(r.modulo(256));
    write_file_atomic(video, garbage);
  }
}

bool has_defect(const SynthSample& s, const char* code) {
  return std::count(s.defects.begin(), s.defects.end(), code) > 0;
}

void write_png(const fs::path& path, const cv::Mat& image, int frame, const std::string& id) {
  try {
    depth::write_depth_png(path, image);
  } catch (const DataError&) {
    fail(Where(path.string(), -1, frame, id), "cannot write depth frame");
  }
}

// The seat of a sit-down or stand-up action: under the seated pelvis, its top just below it.
RoomBox seat_of(const ActionPlan& plan, const PerformerLook& look) {
  double top = 0.45;
  for (double t : {plan.start + plan.duration + 0.1, plan.start - 0.1}) {
    const auto poses = action_poses(plan, t);
    if (poses[0].seated) top = body_joints(poses[0], look)[kinect::kSpineBase].y - 0.1 * look.girth;
  }
  const double hw = 0.21;
  return {{plan.chair_x - hw, 0, plan.chair_z - hw}, {plan.chair_x + hw, top, plan.chair_z + hw}, {90, 70, 55}, 1};
}

void write_sample(const NtuSynthOptions& o, SynthSample& s) {
  const std::string id = s.id.str();
  const int frames = o.frames;
  s.rgb_frames = frames;
  s.depth_frames = has_defect(s, planted::kCountMismatch) ? frames - 4 : frames;
  s.skeleton_frames = has_defect(s, planted::kCountMismatch) ? frames - 2 : frames;
  const ActionPlan plan = plan_action(s.id, o.seed, frames / 30.0);
  std::vector<PerformerLook> looks;
  for (const auto& a : plan.actors) looks.push_back(performer_look(a.performer, o.seed));
  s.figures = static_cast<int>(plan.actors.size());
  for (const auto& a : plan.actors) s.performers.push_back(a.performer);
  Room room = ntu_room(s.id.setup, o.seed);
  if (plan.chair) room.boxes.push_back(seat_of(plan, looks[0]));
  NtuRenderer scene(room, camera_view(s.id.setup, s.id.camera, o.seed),
                    synth_depth_to_color(s.id.setup, s.id.camera, o.seed), cv::Size(o.width, o.height));
  const fs::path video = o.out / "nturgb+d_rgb" / (id + "_rgb.avi");
  const fs::path masked_dir = o.out / "nturgb+d_depth_masked" / id, full_dir = o.out / "nturgb+d_depth" / id;
  if (o.write_masked) fs::create_directories(masked_dir);
  if (o.write_full) fs::create_directories(full_dir);
  EncoderOptions eo;
  eo.codec = o.codec;
  VideoEncoder encoder(video.string(), o.width, o.height, eo);
  ntu::SkeletonSequence skeleton;
  cv::Mat rgb, depth, body, masked;
  const std::uint64_t sample_key = hash_keys(o.seed, hash_string(id));
  const int last = std::max({s.rgb_frames, s.depth_frames, s.skeleton_frames});
  for (int f = 0; f < last; ++f) {
    const double t = f / 30.0;
    const auto poses = action_poses(plan, t);
    std::vector<Pose> joints;
    std::vector<BodyFigure> figures;
    for (std::size_t b = 0; b < poses.size(); ++b) {
      joints.push_back(body_joints(poses[b], looks[b]));
      const cv::Point3d forward = facing(poses[b].yaw);
      figures.push_back({body_parts(joints.back(), looks[b], face_direction(poses[b])), &looks[b], forward});
    }
    if (f == 0) s.subject_distance_m = scene.view().to_camera(joints[0][kinect::kSpineBase]).z;
    KeyedRandom lr(hash_keys(o.seed, hash_string(id), static_cast<std::uint64_t>(f), 0x11647));
    Lighting light;  // drawn per frame: it differs between a pair's frames but carries no time
    light.level = lr.uniform(0.8, 1.0);
    light.sweep = lr.uniform(0.0, 0.12);
    light.phase = lr.uniform(0.0, 2 * M_PI);
    scene.render(figures, light, hash_keys(sample_key, static_cast<std::uint64_t>(f)), rgb, depth, body);
    if (f < s.rgb_frames) encoder.write(rgb);
    if (f < s.depth_frames && !(has_defect(s, planted::kMissingDepthFrame) && f == frames / 2)) {
      char name[32];
      if (o.write_full) {
        std::snprintf(name, sizeof name, "Depth-%08d.png", f + 1);
        write_png(full_dir / name, depth, f, id);
      }
      if (o.write_masked) {
        masked = cv::Mat::zeros(depth.size(), depth.type());
        depth.copyTo(masked, body);
        std::snprintf(name, sizeof name, "MDepth-%08d.png", f + 1);
        write_png(masked_dir / name, masked, f, id);
      }
    }
    if (f < s.skeleton_frames) {
      ntu::SkeletonFrame frame;
      for (std::size_t b = 0; b < joints.size(); ++b)
        frame.bodies.push_back(skeleton_body(joints[b], scene, 72057594037927936ULL + hash_string(id) % 100000 + b,
                                             hash_keys(o.seed, hash_string(id), static_cast<std::uint64_t>(f), b)));
      skeleton.frames.push_back(std::move(frame));
    }
  }
  encoder.finish();
  damage_video(video, s);
  if (!has_defect(s, planted::kMissingSkeleton)) {
    plant_skeleton_defects(skeleton, s);
    write_file_atomic(o.out / "nturgb+d_skeletons" / (id + ".skeleton"), ntu::format_skeleton(skeleton));
  }
}

void check_options(const NtuSynthOptions& o) {
  if (o.out.empty()) fail("synth ntu: --out is required");
  const int samples = o.ids.empty() ? o.samples : static_cast<int>(o.ids.size());
  if (samples < 1) fail("synth ntu: --samples must be at least 1");
  if (o.frames < 8) fail("synth ntu: --frames must be at least 8 (defects need room)");
  if (o.width < 16 || o.height < 16 || o.width % 2 || o.height % 2)
    fail("synth ntu: --width and --height must be even and at least 16 (yuv420p video)");
  for (const auto& d : o.defects)
    if (std::find(planted::all().begin(), planted::all().end(), d) == planted::all().end())
      fail("synth ntu: unknown defect '" + d + "' (known: missing-skeleton, empty-skeleton-frames, " +
           "more-than-2-bodies, frame-count-mismatch, truncated-video, unreadable-video, missing-depth-frame)");
  if (!o.write_masked && !o.write_full) fail("synth ntu: --depth must write masked, full or both");
  for (const auto& id : o.ids)
    if (!id.name.empty() || id.setup < 1 || id.setup > 32 || id.camera < 1 || id.camera > 3 || id.performer < 1 ||
        id.performer > 106 || id.action < 1 || id.action > 120 || id.replication < 1 || id.replication > 2)
      fail("synth ntu: '" + id.str() +
           "' is not an NTU RGB+D sample id (S001-S032, C001-C003, P001-P106, R001-R002, "
           "A001-A120)");
  if (static_cast<int>(o.defects.size()) >= samples)
    fail("synth ntu: " + std::to_string(o.defects.size()) + " defects need at least " +
         std::to_string(o.defects.size() + 1) + " samples (sample 0 stays clean)");
}

nlohmann::json truth_json(const NtuSynthOptions& o, const NtuSynthResult& result) {
  nlohmann::json j;
  j["format"] = "timclr-synth-ntu-truth";
  j["version"] = 2;
  j["depth"] = o.write_full && o.write_masked ? "both" : (o.write_full ? "full" : "masked");
  j["seed"] = o.seed;
  j["rgb_size"] = {o.width, o.height};
  for (const auto& [key, m] : result.depth_to_color)
    j["depth_to_color"][key] = {{m(0, 0), m(0, 1), m(0, 2)}, {m(1, 0), m(1, 1), m(1, 2)}};
  for (const auto& s : result.samples) {
    const CameraView v = camera_view(s.id.setup, s.id.camera, o.seed);
    j["samples"].push_back({{"id", s.id.str()},
                            {"rgb_frames", s.rgb_frames},
                            {"depth_frames", s.depth_frames},
                            {"skeleton_frames", s.skeleton_frames},
                            {"figures", s.figures},
                            {"performers", s.performers},
                            {"motion", motion_name(s.id.action)},
                            {"low_motion", low_motion_action(s.id.action)},
                            {"subject_distance_m", s.subject_distance_m},
                            {"camera",
                             {{"height_m", v.height},
                              {"distance_m", v.distance},
                              {"yaw_deg", v.yaw_deg},
                              {"pitch_deg", v.pitch_deg},
                              {"roll_deg", v.roll_deg}}},
                            {"room_key", ntu_room_key(s.id.setup, o.seed)},
                            {"defects", s.defects}});
  }
  return j;
}

}  // namespace

std::vector<FigureMotion> draw_motions(const ntu::SampleId& id, std::uint64_t seed) {
  KeyedRandom r(hash_keys(seed, hash_string(id.str())));
  auto figure = [&](double x0, double z, double vx) {
    FigureMotion m;
    m.x0 = x0 + r.uniform(-0.1, 0.1);
    m.z = z + r.uniform(-0.2, 0.2);
    m.vx = vx * r.uniform(0.85, 1.15);
    m.height = r.uniform(1.55, 1.85);
    m.frequency = r.uniform(0.8, 1.3);
    m.phase = r.uniform(0, 2 * M_PI);
    auto colour = [&] {
      return cv::Vec3b(static_cast<uchar>(r.modulo(200) + 30), static_cast<uchar>(r.modulo(200) + 30),
                       static_cast<uchar>(r.modulo(200) + 30));
    };
    m.skin = cv::Vec3b(static_cast<uchar>(r.uniform(170, 240)), static_cast<uchar>(r.uniform(120, 190)), 110);
    m.shirt = colour();
    m.trousers = colour();
    return m;
  };
  if (two_person_action(id.action))  // they cross: occlusion
    return {figure(-0.9, 2.7, 0.6), figure(0.9, 3.6, -0.6)};
  // One performer acts mostly in place, as in NTU's single-person actions: a slow drift to either
  // side, so that where the figure stands says little about how far apart two frames are.
  const double x0 = r.uniform(-0.6, 0.6), vx = (r.modulo(2) ? 1 : -1) * r.uniform(0.05, 0.2);
  return {figure(x0, 2.7, vx)};
}

NtuSynthResult generate_ntu(const NtuSynthOptions& o) {
  check_options(o);
  fs::create_directories(o.out / "nturgb+d_rgb");
  fs::create_directories(o.out / "nturgb+d_skeletons");
  if (o.write_masked) fs::create_directories(o.out / "nturgb+d_depth_masked");
  if (o.write_full) fs::create_directories(o.out / "nturgb+d_depth");
  NtuSynthResult result;
  std::set<std::string> distinct;
  for (const auto& id : o.ids)
    if (!distinct.insert(id.str()).second) fail("synth ntu: sample id " + id.str() + " is listed twice");
  for (const auto& id : o.ids.empty() ? synth_sample_ids(o.samples, o.seed, o.ntu120) : o.ids) {
    result.samples.push_back(SynthSample{id, 0, 0, 0, 1, {}, {}, 0});
    result.depth_to_color[id.setup_camera()] = synth_depth_to_color(id.setup, id.camera, o.seed);
  }
  for (std::size_t d = 0; d < o.defects.size(); ++d) result.samples[d + 1].defects.push_back(o.defects[d]);
  ProgressReport progress(o.progress, "synth ntu", result.samples.size(), "samples");
  tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, result.samples.size(), [&](std::size_t i) {
      write_sample(o, result.samples[i]);
      progress.advance();
    });
  });
  progress.finish();
  std::string missing =
      "NTU RGB+D samples with missing skeletons (synthetic, timclr)\n"
      "One sample id per line.\n\n";
  for (const auto& s : result.samples)
    if (std::count(s.defects.begin(), s.defects.end(), planted::kMissingSkeleton)) missing += s.id.str() + "\n";
  write_file_atomic(o.out / "NTU_RGBD120_samples_with_missing_skeletons.txt", missing);
  write_json_atomic(o.out / "synth_truth.json", truth_json(o, result));
  return result;
}

}  // namespace timclr::synth
