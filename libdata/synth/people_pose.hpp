#pragma once
// Poses of the people set: the articulated figure of `synth ntu` (pose_at) standing, walking,
// sitting, bending, crouching or lying, seen in profile and resting on the floor.
#include <string>
#include <vector>

#include "libdata/synth/ntu_scene.hpp"

namespace timclr::synth {

enum class PoseKind { kStanding, kWalking, kSitting, kBending, kCrouching, kLying };

// "standing", "walking", "sitting", "bending", "crouching", "lying" (the order of PoseKind).
const std::vector<std::string>& pose_names();
const std::string& pose_name(PoseKind kind);

// The 25 joints of a figure of `motion` (height, limb swing, phase; `motion.x0`, `motion.z` place
// its spine base; the sign of `motion.vx` is the way it faces) in `kind`, `t` seconds into its
// walk, with its lowest point on the floor plane y = `floor_y` (metres, camera space).
// `arms_forward` (radians) raises both arms to the front, as when holding a walker or crutches.
Pose people_pose(PoseKind kind, const FigureMotion& motion, double t, double floor_y, double arms_forward = 0);

}  // namespace timclr::synth
