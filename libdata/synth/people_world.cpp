#include "libdata/synth/people_world.hpp"

#include <algorithm>
#include <cmath>

#include "libdata/core/random.hpp"

namespace timclr::synth {

namespace {

using namespace kinect;

// Stream keys: one per factor.
enum Stream : std::uint64_t { kCount = 1, kPerson, kBorder, kAid, kFurniture, kOccluder, kDistract, kLight, kDepth };

const cv::Vec3b kMetal(160, 160, 170), kRubber(35, 35, 40);

cv::Vec3b colour(KeyedRandom& r) {
  return cv::Vec3b(static_cast<uchar>(30 + r.modulo(200)), static_cast<uchar>(30 + r.modulo(200)),
                   static_cast<uchar>(30 + r.modulo(200)));
}

FigureMotion figure(KeyedRandom& r, double x, double z) {
  FigureMotion m;
  m.x0 = x;
  m.z = z;
  m.vx = r.uniform() < 0.5 ? -0.6 : 0.6;
  m.height = r.uniform(1.5, 1.9);
  m.frequency = r.uniform(0.8, 1.3);
  m.phase = r.uniform(0, 2 * M_PI);
  m.skin = cv::Vec3b(static_cast<uchar>(r.uniform(90, 240)), static_cast<uchar>(r.uniform(60, 190)),
                     static_cast<uchar>(r.uniform(40, 140)));
  m.shirt = colour(r);
  m.trousers = colour(r);
  return m;
}

PoseKind draw_pose(KeyedRandom& r, const std::vector<double>& weights) {
  double total = 0;
  for (double w : weights) total += w;
  double u = r.uniform() * total;
  for (std::size_t k = 0; k < weights.size(); ++k) {
    if (u < weights[k]) return static_cast<PoseKind>(k);
    u -= weights[k];
  }
  return PoseKind::kStanding;
}

void add(std::vector<Primitive>& out, int instance, const cv::Point3d& a, const cv::Point3d& b, double radius,
         const cv::Vec3b& c) {
  Primitive p;
  p.capsule = {a, b, radius, c};
  p.instance = instance;
  out.push_back(p);
}

// A wheel in the image plane: a ring of short capsules.
void wheel(std::vector<Primitive>& out, int instance, const cv::Point3d& centre, double radius) {
  constexpr int kSegments = 12;
  for (int k = 0; k < kSegments; ++k) {
    const double a = 2 * M_PI * k / kSegments, b = 2 * M_PI * (k + 1) / kSegments;
    add(out, instance, centre + cv::Point3d(radius * std::cos(a), radius * std::sin(a), 0),
        centre + cv::Point3d(radius * std::cos(b), radius * std::sin(b), 0), 0.025, kRubber);
  }
}

// An (empty) wheelchair whose seat front is at x = `front`, facing `f`.
void wheelchair(std::vector<Primitive>& out, int instance, double front, double f, double floor, double z) {
  const double back = front - f * 0.45, seat = floor + 0.5;
  for (double dz : {0.3, -0.3}) wheel(out, instance, {back + f * 0.12, floor + 0.3, z + dz}, 0.3);
  add(out, instance, {front, seat, z}, {back, seat, z}, 0.04, kMetal);
  add(out, instance, {back, seat, z}, {back - f * 0.05, seat + 0.5, z}, 0.04, kMetal);
  add(out, instance, {front, seat, z - 0.25}, {front, floor + 0.06, z - 0.25}, 0.02, kMetal);
  wheel(out, instance, {front, floor + 0.06, z - 0.25}, 0.05);
}

void add_aid(std::vector<Primitive>& out, const PersonPlan& p, const Pose& pose, double f, double floor) {
  const cv::Point3d base = pose[kSpineBase], hand_l = pose[kHandL], hand_r = pose[kHandR];
  switch (p.aid) {
    case 1: {  // walking frame: two uprights each side, joined at hand height
      const double front = std::max(f * hand_l.x, f * hand_r.x) * f + f * 0.05, back = front - f * 0.45;
      const double top = 0.5 * (hand_l.y + hand_r.y);
      for (double dz : {-0.28, 0.28}) {
        for (double x : {front, back})
          add(out, p.instance, {x, floor + 0.02, base.z + dz}, {x, top, base.z + dz}, 0.018, kMetal);
        add(out, p.instance, {front, top, base.z + dz}, {back, top, base.z + dz}, 0.018, kMetal);
      }
      break;
    }
    case 2:  // crutches from each hand to the floor a little ahead
      for (const cv::Point3d& h : {hand_l, hand_r})
        add(out, p.instance, h + cv::Point3d(0, 0.15, 0), {h.x + f * 0.2, floor + 0.02, h.z}, 0.022, kMetal);
      break;
    case 3:  // wheelchair under a sitting person
      wheelchair(out, p.instance, pose[kKneeL].x, f, floor, base.z);
      break;
    case 4:  // pushing an empty wheelchair
      wheelchair(out, p.instance, base.x + f * 1.1, f, floor, base.z);
      break;
    default:
      break;
  }
}

void add_figure(std::vector<Primitive>& out, int instance, const Pose& pose, const FigureMotion& m) {
  for (const Capsule& c : figure_capsules(pose, m)) {
    Primitive p;
    p.capsule = c;
    p.instance = instance;
    out.push_back(p);
  }
}

// A box's front face standing on the floor.
void add_block(std::vector<Primitive>& out, int instance, double x0, double x1, double y0, double y1, double z,
               const cv::Vec3b& c, bool rgb = true, bool depth = true, bool mask = true) {
  Primitive p;
  p.polygon = {{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}};
  p.capsule.colour = c;
  p.instance = instance;
  p.rgb = rgb, p.depth = depth, p.mask = mask;
  out.push_back(p);
}

void add_chair(std::vector<Primitive>& out, int instance, const Pose& pose, double f, double floor) {
  const cv::Point3d hip = pose[kSpineBase];
  const double z = hip.z + 0.12, seat = hip.y - 0.12, back = hip.x - f * 0.15, front = hip.x + f * 0.3;
  const cv::Vec3b wood(120, 80, 45);
  add(out, instance, {back, seat, z}, {front, seat, z}, 0.04, wood);
  add(out, instance, {back, seat, z}, {back, floor, z}, 0.03, wood);
  add(out, instance, {front, seat, z}, {front, floor, z}, 0.03, wood);
  add(out, instance, {back, seat, z}, {back - f * 0.05, seat + 0.5, z}, 0.03, wood);
}

// Furniture between the camera and a person at (x, z): a table, a sofa back, a cabinet or a crate.
void add_occluding_furniture(std::vector<Primitive>& out, int instance, KeyedRandom& r, double x, double z,
                             double floor) {
  const double at = std::max(1.2, z - r.uniform(0.3, 0.8));
  const cv::Vec3b c(static_cast<uchar>(r.uniform(60, 200)), static_cast<uchar>(r.uniform(40, 150)),
                    static_cast<uchar>(r.uniform(30, 110)));
  switch (r.modulo(4)) {
    case 0: {  // table
      const double w = r.uniform(0.5, 0.7), dx = r.uniform(-0.3, 0.3), top = floor + r.uniform(0.7, 0.8);
      add_block(out, instance, x + dx - w, x + dx + w, top - 0.08, top, at, c);  // table top, then legs
      add_block(out, instance, x + dx - w, x + dx - w + 0.06, floor, top, at, c);
      add_block(out, instance, x + dx + w - 0.06, x + dx + w, floor, top, at, c);
      break;
    }
    case 1: {  // sofa back
      const double w = r.uniform(0.7, 1.0), dx = r.uniform(-0.3, 0.3);
      add_block(out, instance, x + dx - w, x + dx + w, floor, floor + r.uniform(0.75, 0.95), at, c);
      break;
    }
    case 2: {  // tall cabinet covering one side
      const double w = r.uniform(0.25, 0.35), side = (r.uniform() < 0.5 ? -1 : 1) * r.uniform(0.1, 0.35);
      add_block(out, instance, x + side - w, x + side + w, floor, floor + r.uniform(1.2, 1.9), at, c);
      break;
    }
    default: {  // crate
      const double w = r.uniform(0.3, 0.45), dx = r.uniform(-0.25, 0.25);
      add_block(out, instance, x + dx - w, x + dx + w, floor, floor + r.uniform(0.4, 0.6), at, c);
      break;
    }
  }
}

void add_distractors(WorldPlan& w, const PeopleSynthOptions& o, const PeopleCamera& cam, std::uint64_t key) {
  KeyedRandom r(hash_keys(key, kDistract));
  int next = kDistractorId;
  if (r.uniform() < o.mannequins) {
    // A mannequin: person-like in RGB (one plain colour), a flat board in depth.
    const double z = r.uniform(2.5, 5.0);
    const auto [lo, hi] = cam.visible_x(z);
    FigureMotion m = figure(r, r.uniform(lo + 0.5, hi - 0.5), z);
    m.skin = m.shirt = m.trousers = cv::Vec3b(static_cast<uchar>(r.uniform(170, 230)), 190, 170);
    const Pose pose = people_pose(PoseKind::kStanding, m, 0, cam.floor_y());
    const int id = next++;
    for (const Capsule& c : figure_capsules(pose, m)) {
      Primitive p;
      p.capsule = c;
      p.instance = id;
      p.depth = false;
      w.primitives.push_back(p);
    }
    add_block(w.primitives, id, m.x0 - 0.3, m.x0 + 0.3, cam.floor_y(), cam.floor_y() + m.height, z + 0.1, {}, false,
              true, false);
    ++w.mannequins;
  }
  if (r.uniform() < o.posters) {
    // A poster of a person on the wall: RGB only, the depth stays the flat wall.
    const double z = cam.wall_z() - 0.02;
    const auto [lo, hi] = cam.visible_x(z);
    const double x = r.uniform(lo + 0.8, hi - 0.8), bottom = cam.floor_y() + r.uniform(0.6, 1.0);
    const int id = next++;
    add_block(w.primitives, id, x - 0.45, x + 0.45, bottom, bottom + 1.3, z + 0.01, {235, 230, 220}, true, false, true);
    FigureMotion m = figure(r, x, z);
    m.height = r.uniform(0.9, 1.1);
    for (const Capsule& c : figure_capsules(people_pose(PoseKind::kStanding, m, 0, bottom + 0.05), m)) {
      Primitive p;
      p.capsule = c;
      p.capsule.a.z = p.capsule.b.z = z;
      p.instance = id;
      p.depth = false;
      w.primitives.push_back(p);
    }
    ++w.posters;
  }
}

double between(KeyedRandom& r, const Range& range) { return r.uniform(range.first, range.second); }

LightEffect draw_light(const PeopleSynthOptions& o, std::uint64_t key) {
  KeyedRandom r(hash_keys(key, kLight));
  const double u = r.uniform();
  LightEffect l;
  if (u < o.low_light) {
    l.condition = "low";
    l.gain = between(r, o.low_light_gain);
    l.noise_sigma = between(r, o.low_light_noise);
  } else if (u < o.low_light + o.over_exposure) {
    l.condition = "over";
    l.gain = between(r, o.over_exposure_gain);
  } else if (u < o.low_light + o.over_exposure + o.colour_cast) {
    static const char* casts[] = {"warm", "cool", "green", "magenta"};
    l.condition = "cast";
    l.cast = casts[r.modulo(4)];
    l.cast_strength = between(r, o.cast_strength);
  }
  return l;
}

DepthDefects draw_depth(const PeopleSynthOptions& o, std::uint64_t key) {
  KeyedRandom r(hash_keys(key, kDepth));
  DepthDefects d;
  d.holes = r.uniform() < o.depth_holes;
  d.flying = r.uniform() < o.flying_pixels;
  d.range = r.uniform() < o.range_limit;
  d.quantise = r.uniform() < o.quantisation;
  d.range_max_m = r.uniform(3.5, 4.5);
  return d;
}

}  // namespace

WorldPlan plan_world(const PeopleSynthOptions& o, const PeopleCamera& cam, std::uint64_t key) {
  WorldPlan w;
  KeyedRandom count(hash_keys(key, kCount));
  const int lo = static_cast<int>(o.people.first), hi = static_cast<int>(o.people.second);
  const int people = lo + static_cast<int>(count.modulo(static_cast<std::uint64_t>(hi - lo + 1)));
  const double floor = cam.floor_y();
  auto place = [&](PersonPlan plan, KeyedRandom& r, double x, double z, bool in_wheelchair) {
    FigureMotion m = figure(r, x, z);
    if (in_wheelchair) plan.pose = PoseKind::kSitting;
    const double arms = plan.aid == 1 ? 0.7 : plan.aid == 2 ? 0.35 : plan.aid == 4 ? 1.1 : 0;
    const Pose pose = people_pose(plan.pose, m, r.uniform(0, 2), floor, arms);
    plan.distance_m = pose[kSpineBase].z;
    add_figure(w.primitives, plan.instance, pose, m);
    const double f = m.vx >= 0 ? 1 : -1;
    add_aid(w.primitives, plan, pose, f, floor);
    if (plan.pose == PoseKind::kSitting && plan.aid != 3)
      add_chair(w.primitives, kFurnitureId + w.furniture++, pose, f, floor);
    w.people.push_back(plan);
  };
  for (int k = 0; k < people; ++k) {
    KeyedRandom r(hash_keys(key, kPerson, static_cast<std::uint64_t>(k)));
    KeyedRandom border(hash_keys(key, kBorder, static_cast<std::uint64_t>(k)));
    KeyedRandom aid(hash_keys(key, kAid, static_cast<std::uint64_t>(k)));
    PersonPlan plan;
    plan.instance = k + 1;
    plan.pose = draw_pose(r, o.pose_weights);
    plan.at_border = border.uniform() < o.truncation;
    if (aid.uniform() < o.aids) plan.aid = 1 + static_cast<int>(aid.modulo(4));
    if (plan.aid && plan.pose != PoseKind::kStanding && plan.pose != PoseKind::kWalking && plan.aid != 3)
      plan.pose = PoseKind::kWalking;  // walkers, crutches and pushing go with standing or walking
    const double z = plan.pose == PoseKind::kLying ? r.uniform(2.2, 4.5) : r.uniform(2.0, 6.0);
    const auto [x_lo, x_hi] = cam.visible_x(z);
    double x = r.uniform(x_lo + 0.5, x_hi - 0.5);
    if (plan.at_border) x = (border.uniform() < 0.5 ? x_lo : x_hi) + border.uniform(-0.3, 0.3);
    place(plan, r, x, z, plan.aid == 3);
    KeyedRandom furniture(hash_keys(key, kFurniture, static_cast<std::uint64_t>(k)));
    if (furniture.uniform() < o.furniture_occlusion)
      add_occluding_furniture(w.primitives, kFurnitureId + w.furniture++, furniture, x, z, floor);
  }
  KeyedRandom occ(hash_keys(key, kOccluder));
  if (!w.people.empty() && occ.uniform() < o.people_occlusion) {
    // Another person steps in front of one of them.
    const PersonPlan target = w.people[occ.modulo(w.people.size())];
    PersonPlan plan;
    plan.instance = people + 1;
    plan.occluder = true;
    plan.pose = occ.uniform() < 0.5 ? PoseKind::kWalking : PoseKind::kStanding;
    const double z = std::max(1.5, target.distance_m - occ.uniform(0.6, 1.2));
    double x = 0;
    for (const auto& p : w.primitives)
      if (p.instance == target.instance) {
        x = p.capsule.a.x;  // the target's spine base
        break;
      }
    place(plan, occ, x + occ.uniform(-0.35, 0.35), z, false);
  }
  add_distractors(w, o, cam, key);
  w.light = draw_light(o, key);
  w.depth = draw_depth(o, key);
  return w;
}

}  // namespace timclr::synth
