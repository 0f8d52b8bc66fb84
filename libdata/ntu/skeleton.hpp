#pragma once
// The NTU RGB+D `.skeleton` text format (Kinect v2, 25 joints per body):
//   line 1: frame count; per frame: body count; per body: one line
//   `bodyID clipedEdges handLeftConfidence handLeftState handRightConfidence handRightState
//    isRestricted leanX leanY trackingState`, then the joint count, then one line per joint
//   `x y z depthX depthY colorX colorY orientationW orientationX orientationY orientationZ trackingState`.
// depthX/Y are pixels of the 512x424 depth image, colorX/Y pixels of the 1920x1080 colour image.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace timclr::ntu {

inline constexpr int kJointCount = 25;
// Beyond any real recording (NTU's longest: about 700 frames, a few MB): a file or a frame count
// above these is refused before it is read or sized.
inline constexpr std::uint64_t kMaxSkeletonBytes = std::uint64_t{64} << 20;
inline constexpr long kMaxSkeletonFrames = 100000;

struct Joint {
  float x = 0, y = 0, z = 0;  // camera space, metres
  float depth_x = 0, depth_y = 0;
  float color_x = 0, color_y = 0;
  float orientation_w = 0, orientation_x = 0, orientation_y = 0, orientation_z = 0;
  int tracking_state = 0;  // 0 not tracked, 1 inferred, 2 tracked
};

struct Body {
  std::uint64_t id = 0;
  int clipped_edges = 0;
  int hand_left_confidence = 0, hand_left_state = 0;
  int hand_right_confidence = 0, hand_right_state = 0;
  int restricted = 0;
  float lean_x = 0, lean_y = 0;
  int tracking_state = 0;
  std::vector<Joint> joints;

  // All joints zero or any coordinate NaN: the real dataset's "empty" frames.
  bool is_empty() const;
};

struct SkeletonFrame {
  std::vector<Body> bodies;
};

struct SkeletonSequence {
  std::vector<SkeletonFrame> frames;
};

// Parses a .skeleton file. DataError "file:line: ..." on any malformed or truncated content, and
// naming the file when it is larger than kMaxSkeletonBytes (refused unread).
SkeletonSequence read_skeleton(const std::filesystem::path& path);
// Same, from text; `name` is used in error messages.
SkeletonSequence parse_skeleton(const std::string& text, const std::string& name);
// Writes the official text layout (the inverse of parse_skeleton).
std::string format_skeleton(const SkeletonSequence& sequence);
// The frame count on line 1 only (cheap; DataError when the file is unreadable or line 1 is bad).
long read_skeleton_frame_count(const std::filesystem::path& path);

}  // namespace timclr::ntu
