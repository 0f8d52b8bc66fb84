#pragma once
// The contents of one people-set image, drawn from the options and keyed randomness: the people
// (pose, aid, placement), what occludes them, the distractors, the light and the depth defects.
// Every factor has its own random stream, so that switching one factor off leaves the others
// (and the people) exactly as they were.
#include <cstdint>
#include <string>
#include <vector>

#include "libdata/synth/people_effects.hpp"
#include "libdata/synth/people_pose.hpp"
#include "libdata/synth/people_scene.hpp"
#include "libdata/synth/people_synth.hpp"

namespace timclr::synth {

// MA's classes for a person with each aid.
inline constexpr const char* kAidNames[] = {"none", "walking_frame", "crutches", "wheelchair", "push_wheelchair"};

struct PersonPlan {
  int instance = 0;  // mask id
  PoseKind pose = PoseKind::kStanding;
  int aid = 0;                               // index into kAidNames
  bool at_border = false, occluder = false;  // occluder: added to hide another person
  double distance_m = 0;
};

struct WorldPlan {
  std::vector<PersonPlan> people;
  std::vector<Primitive> primitives;
  int mannequins = 0, posters = 0, furniture = 0;
  LightEffect light;
  DepthDefects depth;
};

// The plan of image `index`, seen by `camera`.
WorldPlan plan_world(const PeopleSynthOptions& options, const PeopleCamera& camera, std::uint64_t index);

}  // namespace timclr::synth
