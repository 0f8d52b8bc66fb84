#pragma once
// The synthetic NTU RGB+D generator: a tree in the exact release layout (schemas/source-formats.md) —
//   nturgb+d_rgb/<id>_rgb.avi                  RGB video through libavcodec (mpeg4 in AVI)
//   nturgb+d_depth/<id>/Depth-%08d.png         16-bit 512x424 millimetres of the whole room, from 1
//   nturgb+d_depth_masked/<id>/MDepth-%08d.png the same frames under the body mask (0 elsewhere)
//   nturgb+d_skeletons/<id>.skeleton           the official text format
// plus `synth_truth.json` (the known depth->colour maps, each sample's cameras, performers and
// motion, the planted defects and frame counts) and the official-style missing-skeleton list.
//
// What it renders is what NTU RGB+D holds (schemas/synth-ntu.md): actions as motions over the clip
// (ntu_actions.hpp), performers who keep their look in every video (ntu_body.hpp), setups with
// their own camera height and distance, three cameras at -45, 0 and +45 degrees and a room of
// their own, and full-room Kinect depth with the sensor's defects (ntu_room.hpp).
#include <cstdint>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "libdata/core/progress_sink.hpp"
#include "libdata/ntu/sample_id.hpp"
#include "libdata/synth/ntu_scene.hpp"

namespace timclr::synth {

// Defects of the real dataset that the generator can plant, one sample each (never sample 0).
namespace planted {
inline constexpr const char* kMissingSkeleton = "missing-skeleton";
inline constexpr const char* kEmptySkeletonFrames = "empty-skeleton-frames";  // zero and NaN frames
inline constexpr const char* kManyBodies = "more-than-2-bodies";
inline constexpr const char* kCountMismatch = "frame-count-mismatch";  // fewer depth and skeleton frames
inline constexpr const char* kTruncatedVideo = "truncated-video";
inline constexpr const char* kUnreadableVideo = "unreadable-video";
inline constexpr const char* kMissingDepthFrame = "missing-depth-frame";
const std::vector<std::string>& all();
}  // namespace planted

struct NtuSynthOptions {
  std::filesystem::path out;
  int samples = 6;
  int frames = 80;
  int width = 1920, height = 1080;  // RGB video size; smaller sizes scale the full-HD frame
  std::uint64_t seed = 0;
  std::vector<std::string> defects;  // codes from `planted`; each goes to its own sample
  std::string codec = "mpeg4";
  bool write_masked = true, write_full = true;  // which depth releases to write (at least one)
  bool ntu120 = false;                          // ids over NTU-120's setups, performers and actions
  std::vector<ntu::SampleId> ids;               // explicit sample ids (default: synth_sample_ids)
  int threads = 0;                              // 0 = TBB default
  ProgressSink* progress = nullptr;             // null: silent
};

struct SynthSample {
  ntu::SampleId id;
  int rgb_frames = 0, depth_frames = 0, skeleton_frames = 0;
  int figures = 1;
  std::vector<std::string> defects;
  std::vector<int> performers;    // the performers in view (the id's first)
  double subject_distance_m = 0;  // camera z of the first performer's pelvis at frame 0
};

struct NtuSynthResult {
  std::vector<SynthSample> samples;
  std::map<std::string, cv::Matx23d> depth_to_color;  // by "SsssCccc", depth px -> full-HD colour px
};

// The known depth->colour map of a setup+camera (deterministic in seed, setup, camera).
cv::Matx23d synth_depth_to_color(int setup, int camera, std::uint64_t seed);

// The sample ids the generator uses for `count` samples: performances (setup, performer,
// replication, action) each filmed by the three cameras C001-C003, as in NTU RGB+D; distinct,
// deterministic, four performances a setup before the next (a room is shared by many videos),
// performers alternating the cross-subject parts, actions spread over the list (one in five a
// two-person action), so that the standard splits have both parts.
std::vector<ntu::SampleId> synth_sample_ids(int count, std::uint64_t seed, bool ntu120 = false);

// The walking figures of `synth sequences` (two who cross for NTU's two-person actions, else one
// walking mostly in place), deterministic in the id and the seed. `synth ntu` does not use them.
std::vector<FigureMotion> draw_motions(const ntu::SampleId& id, std::uint64_t seed);

// Writes the tree; DataError on bad options or an unwritable output directory.
NtuSynthResult generate_ntu(const NtuSynthOptions& options);

}  // namespace timclr::synth
