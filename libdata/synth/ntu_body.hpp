#pragma once
// The performers of `synth ntu` and their bodies in 3-D: a look keyed by the performer id alone
// (so that P007 looks the same in every setup, camera, replication and action, as in NTU RGB+D),
// a joint-angle pose, the forward kinematics that turns it into Kinect v2's 25 joints in room
// coordinates, and the solid parts (capsules with a surface each) the renderer ray-casts.
//
// Room coordinates: metres, y up, the floor is y = 0; the subject area is around the origin and
// camera C002 looks along +z. A body's own frame is X = its right, Y = up, Z = the way it faces;
// its right is labelled as the Kinect labels it in its mirrored camera space (body_joints).
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "libdata/synth/ntu_scene.hpp"

namespace timclr::synth {

enum class ClothPattern { kSolid, kHorizontalStripes, kVerticalStripes, kChecks, kDots };

struct Cloth {
  cv::Vec3f base, second;  // RGB 0-255; `second` is the pattern's other colour
  ClothPattern pattern = ClothPattern::kSolid;
  double period = 0.08;  // metres between stripes, checks or dots
};

// What a performer looks like; deterministic in (performer, seed) and nothing else.
struct PerformerLook {
  int performer = 0;
  double height = 1.7;                         // metres
  double shoulders = 1, girth = 1, limbs = 1;  // proportions (1 = average)
  cv::Vec3f skin, hair, shoes;                 // RGB 0-255
  int hair_style = 0;                          // 0 short, 1 long, 2 none (shaved)
  Cloth shirt, trousers;
  bool long_sleeves = true, long_trousers = true;
  bool hat = false, bag = false, glasses = false;
  cv::Vec3f hat_colour, bag_colour;
};

PerformerLook performer_look(int performer, std::uint64_t seed);

// One limb: the upper and the lower segment's direction in the parent frame (torso for arms,
// pelvis for legs). `abduct` raises the segment sideways away from the body, `flex` forwards;
// both 0 = hanging straight down. Radians.
struct LimbAngles {
  double upper_abduct = 0.12, upper_flex = 0, lower_abduct = 0.1, lower_flex = 0;
};

// A pose as joint angles (radians) and a placement on the floor (metres, room coordinates).
struct BodyPose {
  double x = 0, z = 0;     // where the pelvis stands
  double yaw = 0;          // facing direction: 0 faces camera C002 (-z), positive turns to +x
  double lift = 0;         // height above resting on the floor (jumps, hops)
  double body_pitch = 0;   // whole body tipped forward about the pelvis (a fall: about pi/2)
  double torso_pitch = 0;  // bend forward at the waist
  double torso_roll = 0;   // lean to the body's right
  double torso_twist = 0;  // turn of the chest to the left
  double head_pitch = 0, head_yaw = 0;
  LimbAngles arm_l, arm_r, leg_l, leg_r;
  bool seated = false;  // sits (a seat is drawn under it; the body still rests on its feet)
};

// Kinect v2's 25 joints (Pose order) in room coordinates.
Pose body_joints(const BodyPose& pose, const PerformerLook& look);

// The unit vector a body of `yaw` faces (room coordinates).
cv::Point3d facing(double yaw);

enum class Surface { kSkin, kHair, kShirt, kTrousers, kShoes, kHat, kBag, kGlasses };

// One solid part: a round-ended cylinder from `a` to `b` (a sphere when a == b).
struct BodyPart {
  cv::Point3d a, b;
  double radius = 0;
  Surface surface = Surface::kSkin;
};

// The parts of a body in `joints` (from body_joints with the same look); `face` is the way its
// face looks (face_direction: where the glasses go, the hair and the backpack behind).
std::vector<BodyPart> body_parts(const Pose& joints, const PerformerLook& look, const cv::Point3d& face);

// The way the face of `pose` looks (room coordinates): its facing turned by the head's pitch and
// yaw, the chest's bend, lean and twist, and the whole body's tip.
cv::Point3d face_direction(const BodyPose& pose);

// Albedo (RGB 0-255) of `surface` at a point `along` metres down a part's axis and `around`
// metres round its circumference.
cv::Vec3f surface_albedo(const PerformerLook& look, Surface surface, double along, double around);

}  // namespace timclr::synth
