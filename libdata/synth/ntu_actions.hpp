#pragma once
// The actions of `synth ntu` as motions: each NTU RGB+D action id (A001-A060, and A061-A120 of
// NTU-120) gets a motion program over the clip (sit down, stand up, pick up, fall, jump, wave,
// kick, two-person interactions, ...), built on the pose families of the people set (stand,
// walk, sit, bend, crouch, lie) and timed per performance, so that frames Δt = 50 apart (1.7 s)
// show a real change of pose. A performance (setup, performer, replication, action) is the same
// motion in all three cameras, as NTU's three Kinects filmed one performance at once.
#include <cstdint>
#include <string>
#include <vector>

#include "libdata/ntu/sample_id.hpp"
#include "libdata/synth/ntu_body.hpp"

namespace timclr::synth {

// NTU's two-person actions: A050-A060 and A106-A120.
bool two_person_action(int action);

// The motion program of an action ("hand-to-head", "pick-up", "sit-down", "fall", ...).
std::string motion_name(int action);

// True for actions whose program barely moves the body (reading, typing, shaking the head ...),
// as some of NTU's do; every other action changes the pose within 1.7 s.
bool low_motion_action(int action);

struct ActorPlan {
  int performer = 0;
  double x = 0, z = 0, yaw = 0;  // start placement (room coordinates, metres / radians)
};

struct ActionPlan {
  int action = 1;
  std::vector<ActorPlan> actors;       // 1, or 2 for a two-person action (actors[0] acts)
  double start = 0.4, duration = 2.0;  // seconds: when the main movement runs
  double amplitude = 1, rate = 1;      // scale of the movement and of its repetitions
  int side = 1;                        // +1: the right hand or leg, -1: the left
  double gap = 0;                      // two-person: metres between the two at the start
  bool chair = false;                  // sit down / stand up: a seat behind actors[0]
  double chair_x = 0, chair_z = 0;     // where the seat stands (room coordinates)
};

// The plan of one performance, deterministic in (setup, performer, replication, action, seed)
// and independent of the camera. `clip_seconds` is the clip's length.
ActionPlan plan_action(const ntu::SampleId& id, std::uint64_t seed, double clip_seconds);

// The actors' poses `t` seconds into the clip.
std::vector<BodyPose> action_poses(const ActionPlan& plan, double t);

}  // namespace timclr::synth
