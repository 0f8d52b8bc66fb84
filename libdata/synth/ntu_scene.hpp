#pragma once
// The synthetic NTU RGB+D scene: articulated person-like figures (Kinect v2's 25 joints) moving
// over a static background, rendered into 512x424 depth (millimetres) and into colour through
// a KNOWN depth->colour affine map, so registration can be checked against ground truth.
#include <array>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace timclr::synth {

// Pinhole model of the Kinect v2 depth camera (pixels of the 512x424 image).
struct DepthCamera {
  double fx = 365.0, fy = 365.0, cx = 256.0, cy = 212.0;
  cv::Point2d project(const cv::Point3d& p) const { return {fx * p.x / p.z + cx, cy - fy * p.y / p.z}; }
};

// How one figure moves; every field is drawn from the sample's seed.
struct FigureMotion {
  double x0 = 0, z = 3.0;                            // start position (metres; x right, z away from the camera)
  double vx = 0.5;                                   // walking speed along x (m/s)
  double height = 1.7;                               // metres
  double frequency = 1.0;                            // limb swings per second
  double phase = 0;                                  // radians
  double arm_amplitude = 0.6, leg_amplitude = 0.35;  // radians
  cv::Vec3b skin, shirt, trousers;                   // RGB colours
};

using Pose = std::array<cv::Point3d, 25>;  // camera space, metres, Kinect v2 joint order

// Kinect v2 joint indices (the order of Pose and of the .skeleton files).
namespace kinect {
enum Joint {
  kSpineBase,
  kSpineMid,
  kNeck,
  kHead,
  kShoulderL,
  kElbowL,
  kWristL,
  kHandL,
  kShoulderR,
  kElbowR,
  kWristR,
  kHandR,
  kHipL,
  kKneeL,
  kAnkleL,
  kFootL,
  kHipR,
  kKneeR,
  kAnkleR,
  kFootR,
  kSpineShoulder,
  kHandTipL,
  kThumbL,
  kHandTipR,
  kThumbR
};
}  // namespace kinect

// One solid body segment: a round-ended cylinder from `a` to `b` (camera space, metres).
struct Capsule {
  cv::Point3d a, b;
  double radius = 0;
  cv::Vec3b colour;  // RGB
};

// The segments a figure is drawn with, in drawing order (bones, torso over-painted in the shirt
// colour, then the head).
std::vector<Capsule> figure_capsules(const Pose& pose, const FigureMotion& motion);

// The static room behind the figures (RGB, `size`): wall gradient, floor, painted furniture and a
// fine texture, deterministic in `seed`.
cv::Mat room_background(cv::Size size, std::uint64_t seed);

// The 25 joints of `motion` at time `t` seconds.
Pose pose_at(const FigureMotion& motion, double t);

// The bones drawn between joints (Kinect v2 joint indices).
const std::vector<std::pair<int, int>>& kinect_bones();

// The room's light in one frame: a global level and a soft sweep across the image (a window, a
// lamp). `synth ntu` draws both per frame, so that the light changes between the frames of a pair
// without telling how far apart in time they are (a learner cannot match pairs by the light).
struct Lighting {
  double level = 1.0;  // global gain
  double sweep = 0.0;  // amplitude of the horizontal sweep (fraction of the level)
  double phase = 0.0;  // radians
};

class SceneRenderer {
 public:
  // `depth_to_color` maps depth pixels to FULL-HD colour pixels; `color_size` is the size of the
  // colour frames produced (a scaled-down full-HD frame when smaller than 1920x1080).
  SceneRenderer(const cv::Matx23d& depth_to_color, cv::Size color_size, std::uint64_t background_seed);

  // Renders the figures (painter's order, far to near: nearer figures occlude farther ones) under
  // `light`. `rgb` is CV_8UC3 RGB, `depth` CV_16UC1 masked (0 off-figure).
  void render(const std::vector<Pose>& figures, const std::vector<FigureMotion>& motions, const Lighting& light,
              cv::Mat& rgb, cv::Mat& depth) const;

  // Full-HD colour coordinates of a depth pixel under the known map.
  cv::Point2d depth_to_color(const cv::Point2d& depth_px) const;
  const DepthCamera& camera() const { return camera_; }

 private:
  cv::Matx23d map_;
  cv::Size size_;
  double scale_;  // output pixels per full-HD pixel
  cv::Mat background_;
  DepthCamera camera_;
};

}  // namespace timclr::synth
