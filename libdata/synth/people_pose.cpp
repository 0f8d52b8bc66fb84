#include "libdata/synth/people_pose.hpp"

#include <algorithm>
#include <cmath>
#include <initializer_list>

namespace timclr::synth {

namespace {

using namespace kinect;

// Turns `joints` about `pivot` in the image plane (x right, y up), counter-clockwise by `angle`:
// with the figure facing +x, a positive angle swings a hanging limb forward.
void turn(Pose& p, std::initializer_list<Joint> joints, const cv::Point3d& pivot, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  for (Joint j : joints) {
    cv::Point3d& q = p[static_cast<std::size_t>(j)];
    const double dx = q.x - pivot.x, dy = q.y - pivot.y;
    q.x = pivot.x + c * dx - s * dy;
    q.y = pivot.y + s * dx + c * dy;
  }
}

constexpr std::initializer_list<Joint> kUpper = {kSpineMid, kSpineShoulder, kNeck,     kHead,   kShoulderL, kElbowL,
                                                 kWristL,   kHandL,         kHandTipL, kThumbL, kShoulderR, kElbowR,
                                                 kWristR,   kHandR,         kHandTipR, kThumbR};
constexpr std::initializer_list<Joint> kLegL = {kKneeL, kAnkleL, kFootL}, kShinL = {kAnkleL, kFootL};
constexpr std::initializer_list<Joint> kLegR = {kKneeR, kAnkleR, kFootR}, kShinR = {kAnkleR, kFootR};
constexpr std::initializer_list<Joint> kArmL = {kElbowL, kWristL, kHandL, kHandTipL, kThumbL};
constexpr std::initializer_list<Joint> kArmR = {kElbowR, kWristR, kHandR, kHandTipR, kThumbR};

cv::Point3d at(const Pose& p, Joint j) { return p[static_cast<std::size_t>(j)]; }

void bend_legs(Pose& p, double thigh, double knee) {
  turn(p, kLegL, at(p, kHipL), thigh);
  turn(p, kShinL, at(p, kKneeL), -knee);
  turn(p, kLegR, at(p, kHipR), thigh);
  turn(p, kShinR, at(p, kKneeR), -knee);
}

}  // namespace

const std::vector<std::string>& pose_names() {
  static const std::vector<std::string> names = {"standing", "walking", "sitting", "bending", "crouching", "lying"};
  return names;
}

const std::string& pose_name(PoseKind kind) { return pose_names()[static_cast<std::size_t>(kind)]; }

Pose people_pose(PoseKind kind, const FigureMotion& motion, double t, double floor_y, double arms_forward) {
  FigureMotion m = motion;
  if (kind != PoseKind::kWalking) m.arm_amplitude = m.leg_amplitude = 0, m.vx = m.vx >= 0 ? 1e-9 : -1e-9;
  m.frequency = kind == PoseKind::kWalking ? m.frequency : 0;
  Pose p = pose_at(m, kind == PoseKind::kWalking ? t : 0);
  const double f = motion.vx >= 0 ? 1.0 : -1.0;  // facing +x or -x
  if (arms_forward != 0) {
    turn(p, kArmL, at(p, kShoulderL), f * arms_forward);
    turn(p, kArmR, at(p, kShoulderR), f * arms_forward);
  }
  const cv::Point3d base = at(p, kSpineBase);
  switch (kind) {
    case PoseKind::kStanding:
    case PoseKind::kWalking:
      break;
    case PoseKind::kSitting:
      bend_legs(p, f * M_PI / 2, f * M_PI / 2);
      turn(p, kUpper, base, -f * 0.1);
      break;
    case PoseKind::kBending:
      turn(p, kUpper, base, -f * (1.0 + 0.4 * std::fabs(std::sin(3.1 * motion.phase))));
      turn(p, kArmL, at(p, kShoulderL), f * 0.9);
      turn(p, kArmR, at(p, kShoulderR), f * 0.9);
      break;
    case PoseKind::kCrouching:
      bend_legs(p, f * 1.9, f * 2.5);
      turn(p, kUpper, base, -f * 0.5);
      turn(p, kArmL, at(p, kShoulderL), f * 0.8);
      turn(p, kArmR, at(p, kShoulderR), f * 0.8);
      break;
    case PoseKind::kLying:
      turn(p, kUpper, base, -f * M_PI / 2);
      bend_legs(p, -f * M_PI / 2, 0);
      break;
  }
  // Rest the lowest joint on the floor (limb radii keep the capsules just above it).
  double lowest = 1e9;
  for (const auto& q : p) lowest = std::min(lowest, q.y);
  const double lift = floor_y + (kind == PoseKind::kLying ? 0.14 : 0.05) - lowest;
  for (auto& q : p) q.y += lift;
  return p;
}

}  // namespace timclr::synth
