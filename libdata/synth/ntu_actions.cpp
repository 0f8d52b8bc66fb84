#include "libdata/synth/ntu_actions.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "libdata/core/random.hpp"
#include "libdata/ntu/filter.hpp"

namespace timclr::synth {

namespace {

enum class Motion {
  kHandToHead,  // drink, eat, brush teeth, phone call, salute ...
  kBothHandsToHead,
  kPickUp,
  kDrop,
  kThrow,
  kSitDown,
  kStandUp,
  kClap,
  kHoldFront,  // reading, writing, typing, play with phone: little movement
  kJacket,
  kShoe,
  kCheer,
  kWave,
  kKick,
  kPocket,
  kHop,
  kJump,
  kPoint,
  kBow,
  kShakeHead,
  kStagger,
  kFall,
  kPainChest,
  kPainBack,
  kNausea,
  kTurnAround,
  kSquat,
  kWalk,
  kArmCircle,
  // two-person
  kPunch,
  kKickOther,
  kPush,
  kPat,
  kPointAt,
  kHug,
  kGive,
  kShakeHands,
  kTowards,
  kApart,
};

struct MotionInfo {
  Motion motion;
  const char* name;
  bool low;  // barely moves the body
};

const std::vector<MotionInfo>& motions() {
  static const std::vector<MotionInfo> m = {{Motion::kHandToHead, "hand-to-head", false},
                                            {Motion::kBothHandsToHead, "both-hands-to-head", false},
                                            {Motion::kPickUp, "pick-up", false},
                                            {Motion::kDrop, "drop", false},
                                            {Motion::kThrow, "throw", false},
                                            {Motion::kSitDown, "sit-down", false},
                                            {Motion::kStandUp, "stand-up", false},
                                            {Motion::kClap, "clap", false},
                                            {Motion::kHoldFront, "hold-in-front", true},
                                            {Motion::kJacket, "jacket", false},
                                            {Motion::kShoe, "shoe", false},
                                            {Motion::kCheer, "cheer", false},
                                            {Motion::kWave, "wave", false},
                                            {Motion::kKick, "kick", false},
                                            {Motion::kPocket, "pocket", false},
                                            {Motion::kHop, "hop", false},
                                            {Motion::kJump, "jump", false},
                                            {Motion::kPoint, "point", false},
                                            {Motion::kBow, "bow", false},
                                            {Motion::kShakeHead, "shake-head", true},
                                            {Motion::kStagger, "stagger", false},
                                            {Motion::kFall, "fall", false},
                                            {Motion::kPainChest, "chest-pain", false},
                                            {Motion::kPainBack, "back-pain", false},
                                            {Motion::kNausea, "nausea", false},
                                            {Motion::kTurnAround, "turn-around", false},
                                            {Motion::kSquat, "squat", false},
                                            {Motion::kWalk, "walk", false},
                                            {Motion::kArmCircle, "arm-circle", false},
                                            {Motion::kPunch, "punch", false},
                                            {Motion::kKickOther, "kick-other", false},
                                            {Motion::kPush, "push", false},
                                            {Motion::kPat, "pat-on-back", false},
                                            {Motion::kPointAt, "point-at", false},
                                            {Motion::kHug, "hug", false},
                                            {Motion::kGive, "give", false},
                                            {Motion::kShakeHands, "shake-hands", false},
                                            {Motion::kTowards, "walk-towards", false},
                                            {Motion::kApart, "walk-apart", false}};
  return m;
}

// NTU RGB+D's 60 actions, in order (A001 drink water ... A060 walking apart).
const Motion kNtu60[60] = {Motion::kHandToHead,
                           Motion::kHandToHead,
                           Motion::kHandToHead,
                           Motion::kHandToHead,  // drink eat teeth hair
                           Motion::kDrop,
                           Motion::kPickUp,
                           Motion::kThrow,
                           Motion::kSitDown,  // drop pick throw sit
                           Motion::kStandUp,
                           Motion::kClap,
                           Motion::kHoldFront,
                           Motion::kHoldFront,  // stand clap read write
                           Motion::kHoldFront,
                           Motion::kJacket,
                           Motion::kJacket,
                           Motion::kShoe,  // tear jacket jacket shoe
                           Motion::kShoe,
                           Motion::kBothHandsToHead,
                           Motion::kBothHandsToHead,
                           Motion::kBothHandsToHead,  // shoe glasses x2 hat
                           Motion::kBothHandsToHead,
                           Motion::kCheer,
                           Motion::kWave,
                           Motion::kKick,  // hat cheer wave kick
                           Motion::kPocket,
                           Motion::kHop,
                           Motion::kJump,
                           Motion::kHandToHead,  // pocket hop jump phone
                           Motion::kHoldFront,
                           Motion::kHoldFront,
                           Motion::kPoint,
                           Motion::kPoint,  // play type point selfie
                           Motion::kHoldFront,
                           Motion::kClap,
                           Motion::kBow,
                           Motion::kShakeHead,  // time rub nod shake
                           Motion::kBothHandsToHead,
                           Motion::kHandToHead,
                           Motion::kClap,
                           Motion::kHoldFront,  // wipe salute palms cross
                           Motion::kNausea,
                           Motion::kStagger,
                           Motion::kFall,
                           Motion::kBothHandsToHead,  // sneeze stagger fall head
                           Motion::kPainChest,
                           Motion::kPainBack,
                           Motion::kHandToHead,
                           Motion::kNausea,  // chest back neck nausea
                           Motion::kWave,    // fan self
                           Motion::kPunch,
                           Motion::kKickOther,
                           Motion::kPush,
                           Motion::kPat,  // A050-A053
                           Motion::kPointAt,
                           Motion::kHug,
                           Motion::kGive,
                           Motion::kPocket,  // A054-A057 (touch pocket)
                           Motion::kShakeHands,
                           Motion::kTowards,
                           Motion::kApart};  // A058-A060

// NTU-120's further single-person actions (A061-A105) and interactions (A106-A120) take these
// programs in turn.
const Motion kSingle120[] = {Motion::kTurnAround, Motion::kSquat,     Motion::kArmCircle, Motion::kWalk,
                             Motion::kPickUp,     Motion::kJump,      Motion::kBow,       Motion::kKick,
                             Motion::kCheer,      Motion::kHoldFront, Motion::kShoe,      Motion::kThrow};
const Motion kPair120[] = {Motion::kPunch, Motion::kPush,      Motion::kHug,     Motion::kGive,    Motion::kShakeHands,
                           Motion::kPat,   Motion::kKickOther, Motion::kPointAt, Motion::kTowards, Motion::kApart};

Motion motion_of(int action) {
  if (action >= 1 && action <= 60) return kNtu60[action - 1];
  if (two_person_action(action)) return kPair120[static_cast<std::size_t>(action - 106) % std::size(kPair120)];
  return kSingle120[static_cast<std::size_t>(std::max(0, action - 61)) % std::size(kSingle120)];
}

const MotionInfo& info(Motion m) {
  for (const auto& i : motions())
    if (i.motion == m) return i;
  return motions().front();
}

double clamp01(double u) { return std::clamp(u, 0.0, 1.0); }
double smooth(double u) {  // smoothstep on [0, 1]
  u = clamp01(u);
  return u * u * (3 - 2 * u);
}
// Rises over the first `a` of the movement, holds, falls back over the part after `b`.
double hold(double u, double a = 0.25, double b = 0.75) {
  if (u <= 0 || u >= 1) return 0;
  return std::min(smooth(u / a), smooth((1 - u) / (1 - b)));
}
double wave(double t, double hz) { return std::sin(2 * M_PI * hz * t); }

LimbAngles& arm(BodyPose& b, int side) { return side > 0 ? b.arm_r : b.arm_l; }
LimbAngles& leg(BodyPose& b, int side) { return side > 0 ? b.leg_r : b.leg_l; }

// Blends a limb towards `target` by `k` (0: as it is, 1: the target).
void blend(LimbAngles& l, const LimbAngles& target, double k) {
  l.upper_abduct += k * (target.upper_abduct - l.upper_abduct);
  l.upper_flex += k * (target.upper_flex - l.upper_flex);
  l.lower_abduct += k * (target.lower_abduct - l.lower_abduct);
  l.lower_flex += k * (target.lower_flex - l.lower_flex);
}

// Walking in place of `b` at `speed` m/s: the gait's limb swings at time t (the caller moves the
// body along its facing).
void gait(BodyPose& b, double t, double speed, double rate) {
  const double hz = 0.9 * rate * std::max(0.4, speed / 0.9), s = wave(t, hz), c = std::cos(2 * M_PI * hz * t);
  const double amp = std::min(1.0, speed / 0.8);
  b.leg_r.upper_flex = 0.45 * amp * s;
  b.leg_l.upper_flex = -0.45 * amp * s;
  b.leg_r.lower_flex = b.leg_r.upper_flex - 0.5 * amp * std::max(0.0, -c);
  b.leg_l.lower_flex = b.leg_l.upper_flex - 0.5 * amp * std::max(0.0, c);
  b.arm_r.upper_flex = -0.4 * amp * s;
  b.arm_l.upper_flex = 0.4 * amp * s;
  b.arm_r.lower_flex = b.arm_r.upper_flex + 0.3 * amp;
  b.arm_l.lower_flex = b.arm_l.upper_flex + 0.3 * amp;
}

// Standing at rest, with a slow sway and breathing so that no two frames are the same picture.
BodyPose standing(const ActorPlan& a, double t, double phase) {
  BodyPose b;
  b.x = a.x, b.z = a.z, b.yaw = a.yaw;
  b.torso_roll = 0.03 * wave(t + phase, 0.23);
  b.torso_pitch = 0.02 * wave(t + phase, 0.31);
  b.head_yaw = 0.08 * wave(t + 2 * phase, 0.17);
  b.arm_l.upper_flex = 0.05 * wave(t + phase, 0.4);
  b.arm_r.upper_flex = -b.arm_l.upper_flex;
  b.arm_l.lower_flex = b.arm_l.upper_flex + 0.15;
  b.arm_r.lower_flex = b.arm_r.upper_flex + 0.15;
  b.leg_l.upper_abduct = b.leg_r.upper_abduct = 0.04;
  b.leg_l.lower_abduct = b.leg_r.lower_abduct = 0.03;
  return b;
}

// Arm targets (fitted by forward kinematics to where the fingertips should end, at 1.7 m): the
// hand at the mouth with the elbow in front of the chest; over the head; on the chest; on the
// lower back; in a trouser pocket; straight up.
const LimbAngles kHandAtFace{-0.4, 0.6, -0.2, 3.1};
const LimbAngles kHandOverHead{2.6, 0.0, -1.0, 3.1};
const LimbAngles kHandOnChest{0.8, 0.4, -1.2, 1.93};
const LimbAngles kHandOnBack{0.4, -1.2, -0.6, 0.17};
const LimbAngles kHandInPocket{0.6, -0.6, -0.4, 0.56};
const LimbAngles kArmForward{0.1, 1.45, 0.08, 1.5};
const LimbAngles kArmUp{2.8, -0.2, 0.0, 3.1};
const LimbAngles kReachDown{0.1, 1.2, 0.05, 1.1};
const LimbAngles kHandInFront{0.2, 0.6, -0.35, 1.5};

// How far behind a standing performer the seat of A008 / A009 stands (metres, its centre).
constexpr double kSeatBack = 0.24;

void sit(BodyPose& b, double k) {
  for (int side : {-1, 1}) {
    leg(b, side).upper_flex = k * M_PI / 2;
    leg(b, side).lower_flex = k * 0.1;
  }
  b.torso_pitch += k * 0.15;
  b.seated = k > 0.5;
}

void crouch(BodyPose& b, double k) {  // bent knees, bent back
  for (int side : {-1, 1}) {
    leg(b, side).upper_flex = k * 1.9;
    leg(b, side).lower_flex = k * (1.9 - 2.4);
  }
  b.torso_pitch += k * 0.5;
}

// Arm, hand and head gestures of the acting actor (the legs stand).; false when `m` is not one of them.
bool act_gesture(Motion m, const ActionPlan& p, double u, double t, BodyPose& b) {
  const int s = p.side;
  const double A = p.amplitude, r = p.rate, h = hold(u);
  switch (m) {
    case Motion::kHandToHead:
      blend(arm(b, s), kHandAtFace, h);
      arm(b, s).lower_flex += 0.15 * h * wave(t, 1.2 * r);
      b.head_pitch -= 0.15 * h;
      break;
    case Motion::kBothHandsToHead:
      for (int side : {-1, 1}) blend(arm(b, side), s > 0 ? kHandAtFace : kHandOverHead, h);
      b.head_pitch += 0.2 * h * A;
      break;
    case Motion::kClap:
      for (int side : {-1, 1}) {
        blend(arm(b, side), kHandInFront, h);
        arm(b, side).lower_abduct -= 0.25 * h * (1 + wave(t, 2.2 * r));
      }
      break;
    case Motion::kHoldFront:
      for (int side : {-1, 1}) blend(arm(b, side), {0.15, 0.5, -0.2, 1.3}, h);
      arm(b, s).lower_flex += 0.1 * h * wave(t, 1.5 * r);
      b.head_pitch += 0.45 * h;
      break;
    case Motion::kJacket: {
      const double k = hold(u, 0.15, 0.85);
      arm(b, s).upper_abduct += 1.3 * k * (0.5 + 0.5 * wave(t, 0.7 * r));
      arm(b, s).upper_flex += -0.6 * k;
      arm(b, -s).upper_flex += 0.8 * k * (0.5 + 0.5 * wave(t + 0.7, 0.7 * r));
      arm(b, -s).lower_flex += 1.6 * k;
      b.torso_twist += 0.35 * k * wave(t, 0.7 * r);
      break;
    }
    case Motion::kCheer:
      for (int side : {-1, 1}) blend(arm(b, side), kArmUp, h * (0.75 + 0.25 * wave(t, 1.6 * r)));
      b.lift += 0.04 * h * std::max(0.0, wave(t, 1.6 * r));
      break;
    case Motion::kWave:
      blend(arm(b, s), kArmUp, h);
      arm(b, s).lower_abduct += 0.5 * h * wave(t, 1.8 * r);
      arm(b, s).upper_flex -= 0.2 * h;
      break;
    case Motion::kPocket:  // reach into a pocket: the arm bends back, the body leans and looks
      blend(arm(b, s), kHandInPocket, h);
      b.torso_roll += s * 0.2 * h;
      b.torso_pitch += 0.25 * h;
      b.head_pitch += 0.4 * h;
      leg(b, -s).upper_flex += 0.3 * h;
      leg(b, -s).lower_flex -= 0.3 * h;
      break;
    case Motion::kPoint:
      blend(arm(b, s), p.action == 32 ? LimbAngles{0.4, 2.2, 0.5, 2.6} : kArmForward, h);
      b.torso_twist += 0.2 * s * h;
      break;
    case Motion::kShakeHead:
      b.head_yaw += 0.5 * h * wave(t, 1.6 * r);
      break;
    case Motion::kPainChest:
      for (int side : {-1, 1}) blend(arm(b, side), kHandOnChest, h);
      b.torso_pitch += 0.45 * h;
      break;
    case Motion::kPainBack:
      blend(arm(b, s), kHandOnBack, h);
      b.torso_pitch += 0.45 * h;
      b.torso_roll += -s * 0.15 * h;
      break;
    case Motion::kArmCircle:
      for (int side : {-1, 1}) {
        const double ph = 2 * M_PI * 0.8 * r * t;
        blend(arm(b, side),
              {1.3 + 0.9 * std::sin(ph), 0.9 * std::cos(ph), 1.3 + 0.9 * std::sin(ph), 0.9 * std::cos(ph)}, h);
      }
      break;
    default:
      return false;
  }
  return true;
}

// Bending, sitting, kicking, hopping and jumping, retching: the legs and the trunk's posture; false
bool act_posture(Motion m, const ActionPlan& p, double u, double t, BodyPose& b) {
  const int s = p.side;
  const double A = p.amplitude, r = p.rate, h = hold(u);
  switch (m) {
    case Motion::kPickUp:
    case Motion::kDrop: {
      const double k = m == Motion::kPickUp ? hold(u, 0.4, 0.6) : 0.6 * hold(u, 0.3, 0.6);
      b.torso_pitch += 1.25 * A * k;
      for (int side : {-1, 1}) {
        leg(b, side).upper_flex = 0.9 * k;
        leg(b, side).lower_flex = 0.9 * k - 1.3 * k;
      }
      blend(arm(b, s), kReachDown, k);
      break;
    }
    case Motion::kSitDown:
    case Motion::kStandUp: {
      const double k = m == Motion::kSitDown ? smooth(u) : 1 - smooth(u);
      sit(b, k);
      const cv::Point3d f = facing(b.yaw);  // back onto the seat behind
      b.x -= f.x * kSeatBack * k, b.z -= f.z * kSeatBack * k;
      b.torso_pitch += 0.5 * std::sin(M_PI * clamp01(u));  // lean forward while moving
      for (int side : {-1, 1}) arm(b, side).upper_flex += 0.4 * k;
      break;
    }
    case Motion::kShoe: {
      const double k = hold(u, 0.3, 0.7);
      b.torso_pitch += 1.0 * k;
      leg(b, s).upper_flex = 1.3 * k;
      leg(b, s).lower_flex = 1.3 * k - 1.6 * k;
      for (int side : {-1, 1}) blend(arm(b, side), kReachDown, k);
      break;
    }
    case Motion::kKick:
    case Motion::kKickOther: {
      const double k = hold(u, 0.45, 0.6);
      leg(b, s).upper_flex = 1.25 * A * k;
      leg(b, s).lower_flex = 1.25 * A * k - 0.9 * (1 - k) * k * 4;
      b.torso_pitch -= 0.25 * k;
      for (int side : {-1, 1}) arm(b, side).upper_abduct += 0.5 * k;
      break;
    }
    case Motion::kHop: {
      const double k = hold(u, 0.1, 0.9);
      leg(b, s).upper_flex = 0.9 * k;
      leg(b, s).lower_flex = 0.9 * k - 1.7 * k;
      b.lift += 0.15 * A * k * std::fabs(wave(t, 0.9 * r));
      for (int side : {-1, 1}) arm(b, side).upper_abduct += 0.4 * k;
      break;
    }
    case Motion::kJump: {
      const double crouch_k = hold(u, 0.25, 0.4) + hold((u - 0.65) / 0.35, 0.3, 0.5);
      const double air = u > 0.4 && u < 0.65 ? std::sin(M_PI * (u - 0.4) / 0.25) : 0;
      crouch(b, 0.45 * crouch_k);
      b.lift += 0.35 * A * air;
      for (int side : {-1, 1}) blend(arm(b, side), kArmUp, air);
      break;
    }
    case Motion::kBow:
      b.torso_pitch += 0.85 * A * hold(u, 0.35, 0.55);
      b.head_pitch += 0.3 * hold(u, 0.35, 0.55);
      break;
    case Motion::kSquat:
      crouch(b, 0.85 * A * hold(u, 0.35, 0.6));
      for (int side : {-1, 1}) blend(arm(b, side), kArmForward, hold(u, 0.35, 0.6));
      break;
    case Motion::kNausea:
      b.torso_pitch += 0.9 * A * hold(u, 0.3, 0.7);
      blend(arm(b, s), kHandAtFace, h);
      blend(arm(b, -s), {0.2, 0.7, -0.3, 1.5}, h);
      break;
    default:
      return false;
  }
  return true;
}

// Moves that carry the body through the room or off its feet: throw, stagger, fall, turn, walk.; false when `m` is not
// one of them.
bool act_travel(Motion m, const ActionPlan& p, double u, double t, BodyPose& b) {
  const int s = p.side;
  const double A = p.amplitude, r = p.rate;
  switch (m) {
    case Motion::kThrow: {
      const double back = hold(u, 0.3, 0.45), fwd = u > 0.45 ? hold((u - 0.45) / 0.55, 0.2, 0.5) : 0;
      blend(arm(b, s), {0.4, -0.9, 0.6, 1.8}, back);
      blend(arm(b, s), {0.15, 1.7, 0.1, 1.8}, fwd);
      b.torso_twist += s * (0.4 * fwd - 0.4 * back);  // the throwing shoulder back, then forward
      b.torso_pitch += 0.3 * fwd;
      break;
    }
    case Motion::kStagger: {
      const double k = hold(u, 0.1, 0.9);
      gait(b, t, 0.5 * k, r);
      b.torso_roll += 0.25 * k * wave(t, 0.45 * r);
      b.yaw += 0.4 * k * wave(t, 0.3 * r);
      const cv::Point3d f = facing(b.yaw), right(f.z, 0, -f.x);  // sideways steps
      const double side_step = 0.35 * std::sin(M_PI * clamp01(u));
      b.x += side_step * right.x, b.z += side_step * right.z;
      break;
    }
    case Motion::kFall: {
      const double k = smooth((u - 0.2) / 0.5);
      for (int side : {-1, 1}) {
        leg(b, side).upper_flex = 0.9 * std::sin(M_PI * k);  // buckle, then in line with the body
        leg(b, side).lower_flex = leg(b, side).upper_flex - 1.2 * std::sin(M_PI * k);
        blend(arm(b, side), {0.5, 1.3, 0.4, 1.2}, std::sin(M_PI * k) + 0.3 * k);
      }
      b.body_pitch = (s > 0 ? 1 : -1) * 1.5 * k;
      const cv::Point3d f = facing(b.yaw);
      const double ahead = (s > 0 ? 0.6 : -0.4) * k;
      b.x += f.x * ahead, b.z += f.z * ahead;
      break;
    }
    case Motion::kTurnAround: {
      const double k = smooth(u);
      b.yaw += s * M_PI * k;
      gait(b, t, 0.35 * std::sin(M_PI * clamp01(u)), r);
      break;
    }
    case Motion::kWalk: {
      const double speed = 0.8 * A;
      gait(b, t, speed * (u > 0 && u < 1 ? 1 : 0.05), r);
      const cv::Point3d f = facing(b.yaw);
      const double dist = speed * p.duration * (clamp01(u) - 0.5);
      b.x += f.x * dist, b.z += f.z * dist;
      break;
    }
    default:
      return false;
  }
  return true;
}

// The two-person actions: the actor's reach and steps, the partner's response.; false when `m` is not one of them.
bool act_partner(Motion m, const ActionPlan& p, double u, double t, std::vector<BodyPose>& bodies) {
  BodyPose& b = bodies[0];
  const int s = p.side;
  const double r = p.rate, h = hold(u);
  switch (m) {
    case Motion::kPunch:
    case Motion::kPointAt:
    case Motion::kGive:
    case Motion::kShakeHands:
    case Motion::kPush:
    case Motion::kPat:
    case Motion::kHug: {
      BodyPose& o = bodies[1];
      const double k = m == Motion::kPunch ? hold(u, 0.45, 0.55) : h;
      const LimbAngles reach = m == Motion::kPat ? LimbAngles{0.5, 1.9, 0.3, 1.9} : kArmForward;
      blend(arm(b, s), reach, k);
      if (m == Motion::kPush || m == Motion::kHug) blend(arm(b, -s), reach, k);
      if (m == Motion::kGive || m == Motion::kShakeHands || m == Motion::kHug)
        blend(arm(o, m == Motion::kShakeHands ? -s : s), kArmForward, k);
      if (m == Motion::kHug) blend(arm(o, -s), kArmForward, k);
      if (m == Motion::kShakeHands) arm(b, s).lower_flex += 0.2 * k * wave(t, 2 * r);
      b.torso_pitch += 0.2 * k;
      // Step in; the other recoils from a punch or a push.
      const cv::Point3d f = facing(b.yaw);
      const double in = std::min(m == Motion::kHug ? 0.35 : 0.15, std::max(0.0, (p.gap - 0.45) / 2)) * k;
      b.x += f.x * in, b.z += f.z * in;
      if (m == Motion::kPunch || m == Motion::kPush) {
        const double back = (m == Motion::kPush ? 0.45 : 0.15) * smooth((u - 0.4) / 0.3);
        o.x += f.x * back, o.z += f.z * back;
        o.torso_pitch -= 0.3 * hold(u, 0.45, 0.7);
        gait(o, t, m == Motion::kPush ? 0.5 * hold(u, 0.45, 0.8) : 0.0, r);
      }
      if (m == Motion::kHug) o.x -= f.x * in, o.z -= f.z * in;
      break;
    }
    case Motion::kTowards:
    case Motion::kApart:
      for (int i = 0; i < 2; ++i) {
        BodyPose& w = bodies[static_cast<std::size_t>(i)];
        if (m == Motion::kApart) w.yaw += M_PI;  // backs to each other
        gait(w, t, 0.8 * (u > 0 && u < 1 ? 1 : 0.05), r);
        const cv::Point3d f = facing(w.yaw);
        // Towards: each stops 0.3 m short of the middle.
        const double reach = m == Motion::kTowards ? std::max(0.0, p.gap / 2 - 0.3) : 1e9;
        const double dist = std::min(reach, 0.8 * p.duration * smooth(u) * 0.5);
        w.x += f.x * dist, w.z += f.z * dist;
      }
      break;

    default:
      return false;
  }
  return true;
}

// The motion of the acting actor (and its partner) of `m` at progress u (0-1) and time t.
void act(Motion m, const ActionPlan& p, double u, double t, std::vector<BodyPose>& bodies) {
  if (act_gesture(m, p, u, t, bodies[0]) || act_posture(m, p, u, t, bodies[0]) || act_travel(m, p, u, t, bodies[0]) ||
      act_partner(m, p, u, t, bodies))
    return;
  throw std::logic_error("synth ntu: motion " + std::to_string(static_cast<int>(m)) + " has no act_ function");
}

}  // namespace

bool two_person_action(int action) { return (action >= 50 && action <= 60) || action >= 106; }

std::string motion_name(int action) { return info(motion_of(action)).name; }

bool low_motion_action(int action) { return info(motion_of(action)).low; }

ActionPlan plan_action(const ntu::SampleId& id, std::uint64_t seed, double clip_seconds) {
  KeyedRandom r(hash_keys(seed, 0xac7104ULL, static_cast<std::uint64_t>(id.setup),
                          static_cast<std::uint64_t>(id.performer), static_cast<std::uint64_t>(id.replication),
                          static_cast<std::uint64_t>(id.action)));
  ActionPlan p;
  p.action = id.action;
  const Motion m = motion_of(id.action);
  // NTU's replications face the two side cameras (C001 at -45 degrees, C003 at +45).
  const double face = (id.replication % 2 == 1 ? -1 : 1) * M_PI / 4 + r.uniform(-0.25, 0.25);
  // The movement takes most of the clip: it starts in its first fifth and lasts 55-85 % of it.
  p.start = clip_seconds * r.uniform(0.03, 0.2);
  p.duration = std::max(0.6, clip_seconds * r.uniform(0.55, 0.85));
  p.amplitude = r.uniform(0.8, 1.15);
  p.rate = r.uniform(0.8, 1.25);
  p.side = r.bernoulli(0.75) ? 1 : -1;
  if (two_person_action(id.action)) {
    // Facing each other across the subject area; the partner is another performer of the set.
    // The partner is another performer of the same cross-subject part (looks are keyed by the
    // performer, so a partner from the other part would carry a test performer into training).
    const bool ntu120 = id.performer > 40 || id.setup > 17 || id.action > 60;
    const auto& train =
        ntu::cross_subject_training_performers(ntu120 ? ntu::Benchmark::kNtu120 : ntu::Benchmark::kNtu60);
    const bool in_train = std::find(train.begin(), train.end(), id.performer) != train.end();
    std::vector<int> part;
    for (int q = 1; q <= (ntu120 ? 106 : 40); ++q)
      if (q != id.performer && (std::find(train.begin(), train.end(), q) != train.end()) == in_train) part.push_back(q);
    const int partner = part[static_cast<std::size_t>(r.modulo(part.size()))];
    const double gap = m == Motion::kTowards ? r.uniform(2.0, 2.6) : (m == Motion::kApart ? 0.7 : r.uniform(0.75, 1.0));
    p.gap = gap;
    const double axis = r.uniform(-0.4, 0.4) + M_PI / 2;  // roughly across the middle camera's view
    const cv::Point3d f = facing(axis);
    const double cx = r.uniform(-0.2, 0.2), cz = r.uniform(-0.2, 0.2);
    p.actors.push_back({id.performer, cx - f.x * gap / 2, cz - f.z * gap / 2, axis});
    p.actors.push_back({partner, cx + f.x * gap / 2, cz + f.z * gap / 2, axis + M_PI});
  } else {
    p.actors.push_back({id.performer, r.uniform(-0.3, 0.3), r.uniform(-0.3, 0.3), face});
  }
  if (m == Motion::kSitDown || m == Motion::kStandUp) {
    p.chair = true;
    const cv::Point3d f = facing(p.actors[0].yaw);
    p.chair_x = p.actors[0].x - kSeatBack * f.x, p.chair_z = p.actors[0].z - kSeatBack * f.z;
  }
  return p;
}

std::vector<BodyPose> action_poses(const ActionPlan& p, double t) {
  std::vector<BodyPose> bodies;
  for (std::size_t i = 0; i < p.actors.size(); ++i)
    bodies.push_back(standing(p.actors[i], t, 1.3 * static_cast<double>(i)));
  const double u = (t - p.start) / p.duration;
  act(motion_of(p.action), p, u, t, bodies);
  return bodies;
}

}  // namespace timclr::synth
