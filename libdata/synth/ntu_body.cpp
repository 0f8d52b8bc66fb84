#include "libdata/synth/ntu_body.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "libdata/core/random.hpp"
#include "libdata/synth/ntu_paint.hpp"

namespace timclr::synth {

namespace {

using namespace kinect;
using P3 = cv::Point3d;

// Rotations of body-frame vectors (X right, Y up, Z forward).
P3 rot_x(const P3& v, double a) {  // positive: up turns forward
  const double c = std::cos(a), s = std::sin(a);
  return {v.x, v.y * c - v.z * s, v.y * s + v.z * c};
}
P3 rot_y(const P3& v, double a) {  // positive: forward turns right
  const double c = std::cos(a), s = std::sin(a);
  return {v.x * c + v.z * s, v.y, -v.x * s + v.z * c};
}
P3 rot_z(const P3& v, double a) {  // positive: up turns left
  const double c = std::cos(a), s = std::sin(a);
  return {v.x * c - v.y * s, v.x * s + v.y * c, v.z};
}
P3 unit(const P3& v) { return paint::unit_or(v, {0, 1, 0}); }

// The chest's turns (bend, lean, twist) of a body-frame vector.
P3 chest_turn(const BodyPose& b, const P3& v) {
  return rot_y(rot_z(rot_x(v, b.torso_pitch), -b.torso_roll), -b.torso_twist);
}

// A segment's direction in its parent frame; side +1 for the right limb, -1 for the left.
P3 limb_direction(double abduct, double flex, double side) {
  return rot_x({side * std::sin(abduct), -std::cos(abduct), 0}, -flex);
}

// Clothes colours as people wear them: mostly dark, grey, blue and earth tones, some bright.
const std::vector<cv::Vec3f>& cloth_palette() {
  static const std::vector<cv::Vec3f> palette = {
      {30, 30, 34},    {60, 62, 70},    {120, 122, 128}, {200, 200, 205}, {235, 235, 230}, {35, 50, 90},
      {60, 90, 150},   {110, 140, 190}, {150, 40, 40},   {190, 70, 50},   {60, 100, 60},   {110, 130, 80},
      {170, 150, 110}, {120, 90, 60},   {220, 190, 60},  {150, 70, 130},  {230, 140, 160}, {40, 120, 130}};
  return palette;
}

cv::Vec3f pick(KeyedRandom& r, const std::vector<cv::Vec3f>& palette) {
  return paint::palette_pick(r, palette, 0.85, 1.15);
}

Cloth draw_cloth(KeyedRandom& r, bool patterned) {
  Cloth c;
  c.base = pick(r, cloth_palette());
  c.second = pick(r, cloth_palette());
  // A pattern must show in luminance, not only in hue (grayscale and hue jitter keep it).
  const auto luma = [](const cv::Vec3f& v) { return 0.299f * v[0] + 0.587f * v[1] + 0.114f * v[2]; };
  if (std::fabs(luma(c.base) - luma(c.second)) < 60)
    c.second = luma(c.base) > 128 ? cv::Vec3f(35, 35, 40) : cv::Vec3f(225, 225, 220);
  c.pattern = patterned ? static_cast<ClothPattern>(1 + r.modulo(4)) : ClothPattern::kSolid;
  c.period = r.uniform(0.04, 0.12);
  return c;
}

// A fixed per-centimetre fabric grain (luminance), so that solid cloth is not flat either.
float grain(double along, double around, std::uint64_t key) {
  const auto u = static_cast<std::int64_t>(std::floor(along * 100)),
             v = static_cast<std::int64_t>(std::floor(around * 100));
  return static_cast<float>(mix64(key ^ (static_cast<std::uint64_t>(u) * 0x9e37u + static_cast<std::uint64_t>(v))) %
                            13) -
         6.f;
}

cv::Vec3f shade(const cv::Vec3f& c, float delta) { return paint::add_luminance(c, delta); }

cv::Vec3f cloth_albedo(const Cloth& c, double along, double around, std::uint64_t key) {
  bool second = false;
  const double p = c.period;
  const auto band = [&](double x) { return static_cast<std::int64_t>(std::floor(x / p)) % 2 != 0; };
  switch (c.pattern) {
    case ClothPattern::kSolid:
      break;
    case ClothPattern::kHorizontalStripes:
      second = band(along);
      break;
    case ClothPattern::kVerticalStripes:
      second = band(around);
      break;
    case ClothPattern::kChecks:
      second = band(along) != band(around);
      break;
    case ClothPattern::kDots: {
      const double u = along / p - std::floor(along / p) - 0.5, v = around / p - std::floor(around / p) - 0.5;
      second = u * u + v * v < 0.09;
      break;
    }
  }
  return shade(second ? c.second : c.base, grain(along, around, key));
}

}  // namespace

PerformerLook performer_look(int performer, std::uint64_t seed) {
  KeyedRandom r(hash_keys(seed, 0x9e5f0a11ULL, static_cast<std::uint64_t>(performer)));
  PerformerLook l;
  l.performer = performer;
  l.height = r.uniform(1.50, 1.92);
  l.shoulders = r.uniform(0.88, 1.15);
  l.girth = r.uniform(0.85, 1.3);
  l.limbs = r.uniform(0.85, 1.2);
  const double tone = r.uniform();  // light to dark skin
  l.skin = {static_cast<float>(235 - 150 * tone), static_cast<float>(190 - 120 * tone),
            static_cast<float>(160 - 100 * tone)};
  static const std::vector<cv::Vec3f> hair = {
      {25, 20, 18}, {60, 40, 25}, {110, 75, 40}, {190, 160, 100}, {150, 150, 150}};
  l.hair = pick(r, hair);
  l.hair_style = static_cast<int>(r.modulo(10) < 6 ? 0 : (r.modulo(4) < 3 ? 1 : 2));
  l.shirt = draw_cloth(r, r.bernoulli(0.6));
  l.trousers = draw_cloth(r, r.bernoulli(0.15));
  l.long_sleeves = r.bernoulli(0.6);
  l.long_trousers = r.bernoulli(0.85);
  l.shoes = pick(r, cloth_palette());
  l.hat = r.bernoulli(0.2);
  l.bag = r.bernoulli(0.2);
  l.glasses = r.bernoulli(0.25);
  l.hat_colour = pick(r, cloth_palette());
  l.bag_colour = pick(r, cloth_palette());
  return l;
}

cv::Point3d facing(double yaw) { return {std::sin(yaw), 0, -std::cos(yaw)}; }

Pose body_joints(const BodyPose& b, const PerformerLook& look) {
  const double s = look.height / 1.7;
  const P3 pelvis(0, 0.90 * s, 0);
  auto torso = [&](const P3& v) { return chest_turn(b, v); };
  Pose p;
  p[kSpineBase] = pelvis;
  p[kSpineMid] = pelvis + torso({0, 0.25 * s, 0});
  p[kSpineShoulder] = pelvis + torso({0, 0.50 * s, 0});
  p[kNeck] = pelvis + torso({0, 0.57 * s, 0});
  p[kHead] = p[kNeck] + torso(rot_y(rot_x({0, 0.13 * s, 0}, b.head_pitch), -b.head_yaw));
  const double sw = 0.18 * s * look.shoulders;
  p[kShoulderL] = p[kSpineShoulder] + torso({-sw, -0.02 * s, 0});
  p[kShoulderR] = p[kSpineShoulder] + torso({sw, -0.02 * s, 0});
  auto arm = [&](const LimbAngles& a, double side, Joint shoulder, Joint elbow, Joint wrist, Joint hand, Joint tip,
                 Joint thumb) {
    const P3 up = torso(limb_direction(a.upper_abduct, a.upper_flex, side));
    const P3 lo = torso(limb_direction(a.lower_abduct, a.lower_flex, side));
    p[elbow] = p[shoulder] + up * (0.28 * s);
    p[wrist] = p[elbow] + lo * (0.25 * s);
    p[hand] = p[wrist] + lo * (0.07 * s);
    p[tip] = p[hand] + lo * (0.06 * s);
    p[thumb] = p[wrist] + unit(lo + torso({0, 0, 1})) * (0.05 * s);
  };
  arm(b.arm_l, -1, kShoulderL, kElbowL, kWristL, kHandL, kHandTipL, kThumbL);
  arm(b.arm_r, 1, kShoulderR, kElbowR, kWristR, kHandR, kHandTipR, kThumbR);
  auto leg = [&](const LimbAngles& a, double side, Joint hip, Joint knee, Joint ankle, Joint foot) {
    p[hip] = pelvis + P3(side * 0.09 * s, -0.03 * s, 0);
    p[knee] = p[hip] + limb_direction(a.upper_abduct, a.upper_flex, side) * (0.42 * s);
    p[ankle] = p[knee] + limb_direction(a.lower_abduct, a.lower_flex, side) * (0.40 * s);
    p[foot] = p[ankle] + rot_x({0, 0, 0.13 * s}, -a.lower_flex);
  };
  leg(b.leg_l, -1, kHipL, kKneeL, kAnkleL, kFootL);
  leg(b.leg_r, 1, kHipR, kKneeR, kAnkleR, kFootR);
  // Tip the whole body about the pelvis, then rest its lowest surface on the floor.
  double lowest = 1e9;
  for (int k = 0; k < 25; ++k) {
    P3& q = p[static_cast<std::size_t>(k)];
    q = pelvis + rot_x(q - pelvis, b.body_pitch);
    const bool trunk = k == kSpineBase || k == kSpineMid || k == kSpineShoulder;
    const double radius = trunk ? 0.15 * look.girth : (k == kHead ? 0.11 : 0.05);
    lowest = std::min(lowest, q.y - radius);
  }
  // Room frame: Z = forward, X (the body's right) = forward x up. The Kinect's camera space and
  // images are mirrored (x grows to the sensor's left): for a performer facing it, ShoulderRight
  // has the larger x and lies on the image's right. A body built with its right on forward x up
  // and seen through an unmirrored camera gives exactly those labels and images.
  const P3 fwd = facing(b.yaw), right(-fwd.z, 0, fwd.x);
  for (auto& q : p) q = P3(b.x, q.y - lowest + b.lift, b.z) + right * q.x + fwd * q.z;
  return p;
}

cv::Point3d face_direction(const BodyPose& b) {
  // The head's forward through the same turns as body_joints: head, chest, whole body, room.
  const P3 head = rot_y(rot_x({0, 0, 1}, b.head_pitch), -b.head_yaw);
  const P3 local = rot_x(chest_turn(b, head), b.body_pitch);
  const P3 fwd = facing(b.yaw), right(-fwd.z, 0, fwd.x);
  return right * local.x + P3(0, local.y, 0) + fwd * local.z;
}

std::vector<BodyPart> body_parts(const Pose& j, const PerformerLook& l, const cv::Point3d& forward) {
  std::vector<BodyPart> out;
  out.reserve(32);
  auto at = [&](Joint k) { return j[static_cast<std::size_t>(k)]; };
  auto add = [&](Joint a, Joint b, double r, Surface s) { out.push_back({at(a), at(b), r, s}); };
  const double g = l.girth, m = l.limbs;
  const Surface forearm = l.long_sleeves ? Surface::kShirt : Surface::kSkin;
  const Surface shin = l.long_trousers ? Surface::kTrousers : Surface::kSkin;
  add(kSpineBase, kSpineMid, 0.135 * g, Surface::kShirt);
  add(kSpineMid, kSpineShoulder, 0.15 * g, Surface::kShirt);
  add(kHipL, kHipR, 0.10 * g, Surface::kTrousers);
  add(kSpineShoulder, kNeck, 0.05, Surface::kSkin);
  for (auto [sh, el, wr, tip] : {std::array<Joint, 4>{kShoulderL, kElbowL, kWristL, kHandTipL},
                                 std::array<Joint, 4>{kShoulderR, kElbowR, kWristR, kHandTipR}}) {
    add(kSpineShoulder, sh, 0.065 * g, Surface::kShirt);
    add(sh, el, 0.048 * m, Surface::kShirt);
    add(el, wr, 0.040 * m, forearm);
    add(wr, tip, 0.033, Surface::kSkin);
  }
  for (auto [hip, kn, an, ft] :
       {std::array<Joint, 4>{kHipL, kKneeL, kAnkleL, kFootL}, std::array<Joint, 4>{kHipR, kKneeR, kAnkleR, kFootR}}) {
    add(hip, kn, 0.075 * m * g, Surface::kTrousers);
    add(kn, an, 0.055 * m, shin);
    add(an, ft, 0.045, Surface::kShoes);
  }
  const P3 head = at(kHead), up = unit(at(kHead) - at(kNeck));
  const P3 face = unit(forward - up * forward.dot(up)), side = up.cross(face);
  out.push_back({head, head, 0.105, Surface::kSkin});
  if (l.hair_style != 2)
    out.push_back({head + up * 0.025 - face * 0.03, head + up * 0.025 - face * 0.03, 0.11, Surface::kHair});
  if (l.hair_style == 1) out.push_back({head - face * 0.06, head - face * 0.07 - up * 0.22, 0.075, Surface::kHair});
  if (l.hat) out.push_back({head + up * 0.07, head + up * 0.11, 0.105, Surface::kHat});
  if (l.glasses)
    out.push_back({head + face * 0.1 - side * 0.055, head + face * 0.1 + side * 0.055, 0.016, Surface::kGlasses});
  if (l.bag) {
    const P3 back = unit(at(kSpineShoulder) - at(kSpineMid));
    const P3 behind = unit(face - back * face.dot(back)) * -(0.13 * g + 0.07);
    out.push_back({at(kSpineShoulder) + behind - back * 0.08, at(kSpineMid) + behind, 0.1, Surface::kBag});
  }
  return out;
}

cv::Vec3f surface_albedo(const PerformerLook& l, Surface s, double along, double around) {
  const std::uint64_t key = hash_keys(static_cast<std::uint64_t>(l.performer), static_cast<std::uint64_t>(s));
  switch (s) {
    case Surface::kSkin:
      return shade(l.skin, 0.4f * grain(along, around, key));
    case Surface::kHair:
      return shade(l.hair, 1.5f * grain(along * 3, around, key));
    case Surface::kShirt:
      return cloth_albedo(l.shirt, along, around, key);
    case Surface::kTrousers:
      return cloth_albedo(l.trousers, along, around, key);
    case Surface::kShoes:
      return shade(l.shoes, grain(along, around, key));
    case Surface::kHat:
      return shade(l.hat_colour, grain(along, around, key));
    case Surface::kBag:
      return shade(l.bag_colour, grain(along, around, key));
    case Surface::kGlasses:
      return {30, 30, 35};
  }
  return l.skin;
}

}  // namespace timclr::synth
