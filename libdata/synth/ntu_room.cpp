#include "libdata/synth/ntu_room.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "libdata/core/random.hpp"
#include "libdata/synth/ntu_paint.hpp"
#include "libdata/synth/people_effects.hpp"

namespace timclr::synth {

namespace {

using P3 = cv::Point3d;

constexpr double kDeg = M_PI / 180.0;

P3 unit(const P3& v) { return paint::unit_or(v, {0, 0, 1}); }

cv::Vec3f jitter(KeyedRandom& r, const cv::Vec3f& c, double k) { return paint::random_gain(r, c, 1 - k, 1 + k); }

cv::Vec3f pick(KeyedRandom& r, const std::vector<cv::Vec3f>& palette, double k = 0.08) {
  return paint::palette_pick(r, palette, 1 - k, 1 + k);
}

const std::vector<cv::Vec3f> kWallPaint = {{225, 222, 210}, {200, 205, 210}, {215, 200, 170}, {180, 200, 215},
                                           {190, 210, 185}, {160, 150, 140}, {235, 215, 200}, {120, 130, 140}};
const std::vector<cv::Vec3f> kFloor = {{150, 110, 70}, {190, 160, 120}, {110, 110, 115}, {200, 200, 195},
                                       {90, 70, 55},   {140, 140, 130}, {80, 95, 120}};
const std::vector<cv::Vec3f> kFurniture = {{120, 80, 50},   {170, 130, 90},  {40, 40, 42},
                                           {230, 230, 225}, {100, 100, 105}, {60, 90, 130},
                                           {150, 50, 45},   {200, 170, 120}, {70, 110, 80}};
const std::vector<cv::Vec3f> kPoster = {{220, 60, 50}, {50, 90, 180}, {240, 200, 60}, {30, 30, 30}, {60, 160, 90}};

// A fixed luminance grain per `cell` metres of a surface.
float grain(double u, double v, double cell, std::uint64_t key, int amplitude) {
  const auto a = static_cast<std::int64_t>(std::floor(u / cell)), b = static_cast<std::int64_t>(std::floor(v / cell));
  const std::uint64_t h = mix64(key ^ (static_cast<std::uint64_t>(a) * 0x9e3779b1ULL + static_cast<std::uint64_t>(b)));
  return static_cast<float>(static_cast<int>(h % static_cast<std::uint64_t>(2 * amplitude + 1)) - amplitude);
}

cv::Vec3f lum(const cv::Vec3f& c, float d) { return paint::add_luminance(c, d); }

bool band(double x, double period) { return static_cast<std::int64_t>(std::floor(x / period)) % 2 != 0; }

// Distance from (x, z) to the segment from `a` to `b` on the floor plane.
double segment_distance(double x, double z, const P3& a, const P3& b) {
  const double dx = b.x - a.x, dz = b.z - a.z, len2 = dx * dx + dz * dz;
  const double t = len2 > 0 ? std::clamp(((x - a.x) * dx + (z - a.z) * dz) / len2, 0.0, 1.0) : 0.0;
  return std::hypot(x - (a.x + t * dx), z - (a.z + t * dz));
}

// True when a box's footprint comes near the subject area or the line of sight of a camera.
bool in_the_way(const RoomBox& b, const std::vector<CameraView>& cams) {
  const double m = 0.35;
  if (b.hi.x > -1.4 && b.lo.x < 1.4 && b.hi.z > -1.4 && b.lo.z < 1.4) return true;
  for (const auto& c : cams)
    for (int i = 0; i <= 8; ++i)
      for (int j = 0; j <= 8; ++j) {
        const double x = b.lo.x + (b.hi.x - b.lo.x) * i / 8.0, z = b.lo.z + (b.hi.z - b.lo.z) * j / 8.0;
        if (segment_distance(x, z, c.position, {0, 0, 0}) < m + 0.3) return true;
      }
  return false;
}

// Width along the wall, depth from it and height (metres) of each kind of furniture.
struct FurnitureSize {
  double w[2], d[2], h[2];
};
constexpr FurnitureSize kFurnitureSizes[5] = {{{0.6, 1.6}, {0.4, 0.6}, {0.8, 2.0}},    // cabinet
                                              {{1.0, 1.8}, {0.6, 0.9}, {0.70, 0.78}},  // table
                                              {{1.6, 2.2}, {0.75, 0.9}, {0.42, 0.5}},  // sofa
                                              {{0.5, 1.0}, {0.3, 0.4}, {1.6, 2.2}},    // shelf
                                              {{0.2, 0.5}, {0.2, 0.5}, {0.15, 0.6}}};  // clutter

void add_furniture(Room& room, KeyedRandom& r, const std::vector<CameraView>& cams) {
  const int wanted = 3 + static_cast<int>(r.modulo(5));  // pieces (a table is five boxes, a sofa two)
  int pieces = 0;
  for (int attempt = 0; attempt < 60 && pieces < wanted; ++attempt) {
    const int kind = static_cast<int>(r.modulo(5));  // cabinet, table, sofa, shelf, clutter
    const FurnitureSize& size = kFurnitureSizes[kind];
    const double w = r.uniform(size.w[0], size.w[1]);
    const double d = r.uniform(size.d[0], size.d[1]);
    const double h = r.uniform(size.h[0], size.h[1]);
    const int wall = static_cast<int>(r.modulo(3));  // back, left, right
    RoomBox b;
    if (wall == 0) {
      const double x = r.uniform(-room.half_width + 0.1, room.half_width - 0.1 - w);
      b.lo = {x, 0, room.back - d - (kind == 4 ? r.uniform(0, 0.6) : 0)}, b.hi = {x + w, h, b.lo.z + d};
    } else {
      const double z = r.uniform(-room.front + 0.3, room.back - 0.1 - w);
      const double x = wall == 1 ? -room.half_width + (kind == 4 ? r.uniform(0, 0.6) : 0) : room.half_width - d;
      b.lo = {wall == 1 ? x : x - (kind == 4 ? r.uniform(0, 0.6) : 0), 0, z}, b.hi = {b.lo.x + d, h, z + w};
    }
    b.colour = pick(r, kFurniture, 0.12);
    b.texture = kind == 2 ? 2 : (r.bernoulli(0.5) ? 1 : 0);
    if (in_the_way(b, cams)) continue;
    bool overlaps = false;
    for (const auto& o : room.boxes)
      overlaps |= b.lo.x < o.hi.x && b.hi.x > o.lo.x && b.lo.z < o.hi.z && b.hi.z > o.lo.z;
    if (overlaps) continue;
    ++pieces;
    if (kind == 1) {  // a table: a top and four legs
      const double top = 0.04, leg = 0.05;
      room.boxes.push_back({{b.lo.x, h - top, b.lo.z}, {b.hi.x, h, b.hi.z}, b.colour, b.texture});
      for (double x : {b.lo.x, b.hi.x - leg})
        for (double z : {b.lo.z, b.hi.z - leg})
          room.boxes.push_back({{x, 0, z}, {x + leg, h - top, z + leg}, b.colour, 0});
      continue;
    }
    room.boxes.push_back(b);
    if (kind == 2) {  // a sofa's back
      RoomBox back = b;
      if (wall == 0) back.lo.z = b.hi.z - 0.2;
      if (wall == 1) back.hi.x = b.lo.x + 0.2;
      if (wall == 2) back.lo.x = b.hi.x - 0.2;
      back.hi.y = 0.85;
      room.boxes.push_back(back);
    }
  }
}

void add_decals(Room& room, KeyedRandom& r) {
  auto wall_span = [&](int wall) {
    return wall == 0 || wall == 3 ? std::pair{-room.half_width, room.half_width} : std::pair{-room.front, room.back};
  };
  auto place = [&](int kind, int wall, double w, double v0, double v1, const cv::Vec3f& c, const cv::Vec3f& s) {
    const auto [lo, hi] = wall_span(wall);
    if (hi - lo < w + 0.4) return;
    const double u0 = r.uniform(lo + 0.2, hi - 0.2 - w);
    room.decals.push_back({wall, u0, u0 + w, v0, v1, kind, c, s});
  };
  // Every draw into a named value first: the order of a call's arguments is unspecified.
  const int windows = 1 + static_cast<int>(r.modulo(2));
  for (int i = 0; i < windows; ++i) {
    const int wall = static_cast<int>(r.modulo(3));
    const double w = r.uniform(0.8, 1.8), v0 = r.uniform(0.8, 1.0), v1 = r.uniform(1.9, 2.3);
    const cv::Vec3f frame = pick(r, kFurniture);
    place(0, wall, w, v0, v1, {235, 242, 255}, frame);
  }
  const int posters = static_cast<int>(r.modulo(4));
  for (int i = 0; i < posters; ++i) {
    const int wall = static_cast<int>(r.modulo(3));
    const double w = r.uniform(0.4, 0.9), v0 = r.uniform(1.1, 1.5), v1 = v0 + r.uniform(0.5, 0.9);
    const cv::Vec3f a = pick(r, kPoster), b = pick(r, kPoster);
    place(1, wall, w, v0, v1, a, b);
  }
  if (r.bernoulli(0.6)) {
    const int wall = static_cast<int>(r.modulo(3));
    const cv::Vec3f door = pick(r, kFurniture);
    place(2, wall, 0.9, 0, 2.05, door, {40, 40, 40});
  }
}

struct Hit {
  double t = 0;      // camera z of the hit (0: none)
  P3 point, normal;  // room coordinates
  int surface = 0;   // 0 floor, 1 ceiling, 2 wall, 3 box
  int wall = -1, box = -1;
};

Hit cast_room(const Room& room, const P3& o, const P3& w) {
  Hit h;
  double t = 1e18;
  auto consider = [&](double tt, int surface, int wall, const P3& n) {
    if (tt > 1e-6 && tt < t) t = tt, h.surface = surface, h.wall = wall, h.normal = n, h.box = -1;
  };
  if (w.y < 0) consider(-o.y / w.y, 0, -1, {0, 1, 0});
  if (w.y > 0) consider((room.ceiling - o.y) / w.y, 1, -1, {0, -1, 0});
  if (w.x > 0) consider((room.half_width - o.x) / w.x, 2, 2, {-1, 0, 0});
  if (w.x < 0) consider((-room.half_width - o.x) / w.x, 2, 1, {1, 0, 0});
  if (w.z > 0) consider((room.back - o.z) / w.z, 2, 0, {0, 0, -1});
  if (w.z < 0) consider((-room.front - o.z) / w.z, 2, 3, {0, 0, 1});
  for (std::size_t k = 0; k < room.boxes.size(); ++k) {
    const RoomBox& b = room.boxes[k];
    double t0 = 0, t1 = 1e18;
    int axis = -1;
    double sign = 0;
    bool miss = false;
    for (int a = 0; a < 3 && !miss; ++a) {
      const double oa = a == 0 ? o.x : (a == 1 ? o.y : o.z), wa = a == 0 ? w.x : (a == 1 ? w.y : w.z);
      const double lo = a == 0 ? b.lo.x : (a == 1 ? b.lo.y : b.lo.z), hi = a == 0 ? b.hi.x : (a == 1 ? b.hi.y : b.hi.z);
      if (std::fabs(wa) < 1e-12) {
        miss = oa < lo || oa > hi;
        continue;
      }
      double ta = (lo - oa) / wa, tb = (hi - oa) / wa;
      double s = -1;
      if (ta > tb) std::swap(ta, tb), s = 1;
      if (ta > t0) t0 = ta, axis = a, sign = s;
      t1 = std::min(t1, tb);
      miss = t0 > t1;
    }
    if (!miss && axis >= 0 && t0 < t) {
      t = t0, h.surface = 3, h.box = static_cast<int>(k), h.wall = -1;
      h.normal = {axis == 0 ? sign : 0, axis == 1 ? sign : 0, axis == 2 ? sign : 0};
    }
  }
  h.t = t < 1e17 ? t : 0;
  h.point = o + w * h.t;
  return h;
}

// The albedo of the room at `h`; `glass` is set on a window (the Kinect reads nothing there).
cv::Vec3f room_albedo(const Room& room, const Hit& h, bool& glass) {
  glass = false;
  const P3& p = h.point;
  const std::uint64_t key = room.key;
  if (h.surface == 1) return lum(room.ceiling_colour, grain(p.x, p.z, 0.05, key, 3));
  if (h.surface == 0) {
    const double s = room.pattern_scale;
    switch (room.floor_pattern) {
      case 0: {  // tiles with grout
        const double fu = p.x / s - std::floor(p.x / s), fv = p.z / s - std::floor(p.z / s);
        if (fu < 0.03 || fv < 0.03) return lum(room.floor_colour, -50);
        return lum(band(p.x, s) != band(p.z, s) ? room.floor_second : room.floor_colour, grain(p.x, p.z, 0.02, key, 6));
      }
      case 1: {  // planks along x
        const double w = 0.14;
        const auto plank = static_cast<std::int64_t>(std::floor(p.z / w));
        const float shade =
            static_cast<float>(static_cast<int>(mix64(key + static_cast<std::uint64_t>(plank)) % 41) - 20);
        if (p.z / w - std::floor(p.z / w) < 0.04) return lum(room.floor_colour, -45);
        return lum(room.floor_colour, shade + grain(p.x * 0.2, p.z * 3, 0.01, key, 8));
      }
      default:
        return lum(room.floor_colour, grain(p.x, p.z, 0.01, key, 14));
    }
  }
  if (h.surface == 3) {
    const RoomBox& b = room.boxes[static_cast<std::size_t>(h.box)];
    // Darken near the edges so that the shape reads in colour too.
    const double ex = std::min(p.x - b.lo.x, b.hi.x - p.x), ey = std::min(p.y - b.lo.y, b.hi.y - p.y),
                 ez = std::min(p.z - b.lo.z, b.hi.z - p.z);
    const double edge = std::min({h.normal.x != 0 ? 1.0 : ex, h.normal.y != 0 ? 1.0 : ey, h.normal.z != 0 ? 1.0 : ez});
    float d = edge < 0.015 ? -40.f : 0.f;
    if (b.texture == 1) d += 12.f * static_cast<float>(std::sin((p.x + p.z) * 40 + 3 * std::sin(p.y * 7)));
    if (b.texture == 2) d += grain(p.x + p.z, p.y, 0.008, key, 12);
    return lum(b.colour, d + grain(p.x + p.z, p.y, 0.03, key, 4));
  }
  // A wall: its decals, then the skirting and the wall's own pattern.
  const double u = (h.wall == 0 || h.wall == 3) ? p.x : p.z, v = p.y;
  for (const auto& d : room.decals) {
    if (d.wall != h.wall || u < d.u0 || u > d.u1 || v < d.v0 || v > d.v1) continue;
    const double mu = std::min(u - d.u0, d.u1 - u), mv = std::min(v - d.v0, d.v1 - v);
    if (d.kind == 0) {  // window: frame, mullions, bright sky
      if (mu < 0.05 || mv < 0.05 || std::fabs(u - 0.5 * (d.u0 + d.u1)) < 0.025) return d.second;
      glass = true;
      return lum(d.colour, static_cast<float>(-25 * (v - d.v0)));
    }
    if (d.kind == 1) return mu < 0.02 || mv < 0.02 ? cv::Vec3f(245, 245, 245) : (band(v, 0.12) ? d.colour : d.second);
    return mu < 0.04 || (mv > 0.3 && std::fabs(mv - 0.5 * (d.v1 - d.v0)) < 0.02) ? d.second : lum(d.colour, -10);
  }
  if (v < 0.1) return room.trim_colour;
  const float g = grain(u, v, 0.02, key, 4);
  switch (room.wall_pattern) {
    case 1:
      return lum(band(u, room.pattern_scale * 0.5) ? room.wall_colour : lum(room.wall_colour, -35), g);
    case 2:
      return v < 0.9 ? lum(room.trim_colour, g) : (v < 0.93 ? lum(room.trim_colour, -40) : lum(room.wall_colour, g));
    case 3: {  // brick
      const double row = std::floor(v / 0.075), off = std::fmod(row, 2.0) * 0.1;
      const double bu = (u + off) / 0.2 - std::floor((u + off) / 0.2), bv = v / 0.075 - row;
      if (bu < 0.05 || bv < 0.12) return cv::Vec3f(200, 195, 185);
      return lum(room.wall_colour, grain(u + off, v, 0.2, key, 18) + g);
    }
    default:
      return lum(room.wall_colour, g);
  }
}

// The first hit of the ray (origin 0, direction d) on the capsule a-b of radius r; 0 for none.
double ray_capsule(const P3& d, const P3& a, const P3& b, double r) {
  const P3 ba = b - a, oa = -a;
  const double dd = d.dot(d), baba = ba.dot(ba);
  auto sphere = [&](const P3& oc) {
    const double bb = d.dot(oc), cc = oc.dot(oc) - r * r, disc = bb * bb - dd * cc;
    return disc > 0 ? (-bb - std::sqrt(disc)) / dd : 0.0;
  };
  if (baba < 1e-12) return sphere(oa);
  const double bard = ba.dot(d), baoa = ba.dot(oa), rdoa = d.dot(oa), oaoa = oa.dot(oa);
  const double qa = baba * dd - bard * bard, qb = baba * rdoa - baoa * bard,
               qc = baba * oaoa - baoa * baoa - r * r * baba;
  const double disc = qb * qb - qa * qc;
  if (disc < 0) return 0;
  if (qa > 1e-12) {
    const double t = (-qb - std::sqrt(disc)) / qa, y = baoa + t * bard;
    if (y > 0 && y < baba) return t;
    return sphere(y <= 0 ? oa : P3(-b.x, -b.y, -b.z));
  }
  const double ta = sphere(oa), tb = sphere(P3(-b.x, -b.y, -b.z));  // along the axis: the nearer cap
  return ta > 0 && tb > 0 ? std::min(ta, tb) : std::max({ta, tb, 0.0});
}

}  // namespace

cv::Point3d CameraView::to_camera(const cv::Point3d& p) const {
  const cv::Vec3d v = rotation * cv::Vec3d(p.x - position.x, p.y - position.y, p.z - position.z);
  return {v[0], v[1], v[2]};
}

CameraView camera_view(int setup, int camera, std::uint64_t seed) {
  KeyedRandom r(hash_keys(seed, 0x5e70ca3ULL, static_cast<std::uint64_t>(setup)));
  KeyedRandom rc(hash_keys(seed, 0xca3e7aULL, static_cast<std::uint64_t>(setup), static_cast<std::uint64_t>(camera)));
  CameraView v;
  v.setup = setup, v.camera = camera;
  v.height = r.uniform(0.6, 1.9);
  v.distance = r.uniform(2.0, 3.6);
  const double target_y = r.uniform(0.85, 1.05);
  v.yaw_deg = (camera - 2) * 45.0 + rc.uniform(-3, 3);
  v.roll_deg = rc.uniform(-1.5, 1.5);
  const double yaw = v.yaw_deg * kDeg;
  v.position = {v.distance * std::sin(yaw), v.height, -v.distance * std::cos(yaw)};
  const P3 forward = unit(P3(0, target_y, 0) - v.position);
  v.pitch_deg = std::asin(forward.y) / kDeg;
  P3 right = unit(P3(0, 1, 0).cross(forward)), up = forward.cross(right);
  const double c = std::cos(v.roll_deg * kDeg), s = std::sin(v.roll_deg * kDeg);
  const P3 right2 = right * c + up * s, up2 = up * c - right * s;
  v.rotation = cv::Matx33d(right2.x, right2.y, right2.z, up2.x, up2.y, up2.z, forward.x, forward.y, forward.z);
  return v;
}

std::uint64_t ntu_room_key(int setup, std::uint64_t seed) {
  return hash_keys(seed, 0x4e54555220524f4fULL /* "NTU ROO" */, static_cast<std::uint64_t>(setup), 0x6d);
}

Room ntu_room(int setup, std::uint64_t seed) {
  Room room;
  room.key = ntu_room_key(setup, seed);
  KeyedRandom r(room.key);
  std::vector<CameraView> cams;
  for (int c = 1; c <= 3; ++c) cams.push_back(camera_view(setup, c, seed));
  const double d = cams[1].distance;
  room.half_width = std::max(r.uniform(2.6, 4.5), d * std::sin(48 * kDeg) + 0.6);
  room.front = d + r.uniform(0.4, 1.5);
  room.back = r.uniform(1.4, 3.2);
  room.ceiling = r.uniform(2.5, 3.2);
  room.wall_colour = pick(r, kWallPaint);
  room.trim_colour = r.bernoulli(0.5) ? lum(room.wall_colour, -60) : pick(r, kFurniture);
  room.floor_colour = pick(r, kFloor);
  room.floor_second = r.bernoulli(0.5) ? lum(room.floor_colour, 50) : pick(r, kFloor);
  room.ceiling_colour = jitter(r, {235, 235, 230}, 0.05);
  room.wall_pattern = static_cast<int>(r.modulo(4));
  room.floor_pattern = static_cast<int>(r.modulo(3));
  room.pattern_scale = r.uniform(0.3, 0.6);
  add_furniture(room, r, cams);
  add_decals(room, r);
  room.light = unit({r.uniform(-0.6, 0.6), 1.0, r.uniform(-0.6, 0.3)});
  room.ambient = r.uniform(0.45, 0.65);
  return room;
}

NtuRenderer::NtuRenderer(const Room& room, const CameraView& view, const cv::Matx23d& map, cv::Size size)
    : room_(room), view_(view), map_(map), scale_(size.width / 1920.0, size.height / 1080.0) {
  cv::invertAffineTransform(map_, inverse_);
  depth_grid_.size = {512, 424};
  colour_grid_.size = size;
  for (int j = 0; j < 424; ++j)
    for (int i = 0; i < 512; ++i)
      depth_grid_.rays.emplace_back(static_cast<float>((i - camera_.cx) / camera_.fx),
                                    static_cast<float>(-(j - camera_.cy) / camera_.fy), 1.f);
  for (int v = 0; v < size.height; ++v)
    for (int u = 0; u < size.width; ++u) {
      // Output pixel -> full-HD pixel (centres aligned, as sws_scale) -> depth-camera plane.
      const double cx = (u + 0.5) / scale_.x - 0.5, cy = (v + 0.5) / scale_.y - 0.5;
      const double dx = inverse_(0, 0) * cx + inverse_(0, 1) * cy + inverse_(0, 2);
      const double dy = inverse_(1, 0) * cx + inverse_(1, 1) * cy + inverse_(1, 2);
      colour_grid_.rays.emplace_back(static_cast<float>((dx - camera_.cx) / camera_.fx),
                                     static_cast<float>(-(dy - camera_.cy) / camera_.fy), 1.f);
    }
  const cv::Matx33d to_room = view_.rotation.t();
  const P3 light_room = room_.light;
  auto room_dir = [&](const cv::Point3f& d) {
    const cv::Vec3d w = to_room * cv::Vec3d(d.x, d.y, d.z);
    return P3(w[0], w[1], w[2]);
  };
  for (Grid* g : {&depth_grid_, &colour_grid_}) {
    const bool colour = g == &colour_grid_;
    g->room_t.create(g->size, CV_32F);
    if (colour) room_rgb_.create(g->size, CV_32FC3);
    for (int v = 0; v < g->size.height; ++v) {
      auto* t = g->room_t.ptr<float>(v);
      auto* rgb = colour ? room_rgb_.ptr<cv::Vec3f>(v) : nullptr;
      for (int u = 0; u < g->size.width; ++u) {
        const Hit h =
            cast_room(room_, view_.position, room_dir(g->rays[static_cast<std::size_t>(v * g->size.width + u)]));
        bool glass = false;
        const cv::Vec3f albedo = room_albedo(room_, h, glass);
        t[u] = static_cast<float>(h.t);
        if (!colour && glass) t[u] = 0;  // no reading through glass
        if (colour) {
          const double diffuse = std::max(0.0, h.normal.dot(light_room));
          const float k = glass ? 1.f : static_cast<float>(room_.ambient + (1 - room_.ambient) * diffuse);
          rgb[u] = albedo * k;
        }
      }
    }
  }
  // Dark and shiny spots the Kinect does not read: a few fixed holes in the room per camera.
  DepthDefects holes;
  holes.holes = true;
  cv::Mat mm;
  depth_grid_.room_t.convertTo(mm, CV_16U, 1000.0);
  apply_depth_defects(mm, holes, hash_keys(room_.key, static_cast<std::uint64_t>(view_.camera), 0x401e5));
  depth_grid_.room_t.setTo(0, mm == 0);
}

cv::Point2d NtuRenderer::depth_to_color(const cv::Point2d& d) const {
  return {map_(0, 0) * d.x + map_(0, 1) * d.y + map_(0, 2), map_(1, 0) * d.x + map_(1, 1) * d.y + map_(1, 2)};
}

cv::Rect NtuRenderer::pixel_box(const Grid& grid, bool colour, const P3& a, const P3& b, double r) const {
  const double z = std::max(0.05, std::min(a.z, b.z) - r);
  // A sphere off the axis projects stretched: pad by the larger slope of the two ends.
  const double slope = std::max(a.x * a.x + a.y * a.y, b.x * b.x + b.y * b.y) / (z * z);
  const double pad = r * camera_.fx / z * (1 + slope) + 2;
  const cv::Point2d pa = camera_.project(a), pb = camera_.project(b);
  double x0 = std::min(pa.x, pb.x) - pad, x1 = std::max(pa.x, pb.x) + pad;
  double y0 = std::min(pa.y, pb.y) - pad, y1 = std::max(pa.y, pb.y) + pad;
  if (colour) {
    double u0 = 1e18, u1 = -1e18, v0 = 1e18, v1 = -1e18;
    for (const cv::Point2d& q : {cv::Point2d(x0, y0), cv::Point2d(x1, y0), cv::Point2d(x0, y1), cv::Point2d(x1, y1)}) {
      const cv::Point2d f = depth_to_color(q);
      const cv::Point2d c((f.x + 0.5) * scale_.x - 0.5, (f.y + 0.5) * scale_.y - 0.5);
      u0 = std::min(u0, c.x), u1 = std::max(u1, c.x), v0 = std::min(v0, c.y), v1 = std::max(v1, c.y);
    }
    x0 = u0 - 1, x1 = u1 + 1, y0 = v0 - 1, y1 = v1 + 1;
  }
  const cv::Rect box(cvFloor(x0), cvFloor(y0), cvCeil(x1 - x0) + 1, cvCeil(y1 - y0) + 1);
  return box & cv::Rect({0, 0}, grid.size);
}

void NtuRenderer::cast_bodies(const Grid& grid, const std::vector<BodyFigure>& figures, bool colour, cv::Mat& t,
                              cv::Mat& part) const {
  part.create(grid.size, CV_32S);
  part.setTo(-1);
  for (std::size_t f = 0; f < figures.size(); ++f)
    for (std::size_t k = 0; k < figures[f].parts.size(); ++k) {
      const BodyPart& p = figures[f].parts[k];
      const cv::Rect box = pixel_box(grid, colour, p.a, p.b, p.radius);
      const int id = static_cast<int>(f * 256 + k);
      for (int v = box.y; v < box.y + box.height; ++v) {
        auto* tr = t.ptr<float>(v);
        auto* pr = part.ptr<int>(v);
        for (int u = box.x; u < box.x + box.width; ++u) {
          const cv::Point3f& d = grid.rays[static_cast<std::size_t>(v * grid.size.width + u)];
          const double hit = ray_capsule({d.x, d.y, d.z}, p.a, p.b, p.radius);
          if (hit > 0 && (tr[u] == 0 || hit < tr[u])) tr[u] = static_cast<float>(hit), pr[u] = id;
        }
      }
    }
}

void NtuRenderer::render(const std::vector<BodyFigure>& room_figures, const Lighting& light, std::uint64_t key,
                         cv::Mat& rgb, cv::Mat& depth, cv::Mat& body) const {
  // The bodies in camera space.
  std::vector<BodyFigure> figures = room_figures;
  for (auto& f : figures) {
    for (auto& p : f.parts) p.a = view_.to_camera(p.a), p.b = view_.to_camera(p.b);
    const cv::Vec3d fw = view_.rotation * cv::Vec3d(f.forward.x, f.forward.y, f.forward.z);
    f.forward = {fw[0], fw[1], fw[2]};
  }
  // Depth: the nearest surface's z, then the sensor.
  cv::Mat t = depth_grid_.room_t.clone(), part;
  cast_bodies(depth_grid_, figures, false, t, part);
  // Gaussian noise (the sum of four uniforms of one 64-bit draw per pixel, scaled to unit
  // variance: Irwin-Hall, within 1 % of a normal's quantiles over +-2.5 sigma).
  const float sigma = static_cast<float>(kinect.noise_mm_at_1m);  // mm at 1 m, times z^2 in m
  depth.create(t.size(), CV_16U);
  for (int y = 0; y < t.rows; ++y) {
    const float* tr = t.ptr<float>(y);
    auto* out = depth.ptr<std::uint16_t>(y);
    for (int x = 0; x < t.cols; ++x) {
      if (tr[x] == 0) {
        out[x] = 0;
        continue;
      }
      const std::uint64_t h = mix64(key + static_cast<std::uint64_t>(y * t.cols + x));
      const float n =
          (static_cast<float>((h & 0xffff) + ((h >> 16) & 0xffff) + ((h >> 32) & 0xffff) + (h >> 48)) / 65535.f - 2.f) *
          1.7320508f;
      out[x] = cv::saturate_cast<std::uint16_t>(1000.f * tr[x] + n * sigma * tr[x] * tr[x]);
    }
  }
  DepthDefects sensor;
  sensor.flying = kinect.flying;
  sensor.quantise = kinect.quantise;
  sensor.range = true;
  sensor.range_max_m = kinect.range_max_m;
  apply_depth_defects(depth, sensor, hash_keys(key, 0xf1));
  // The body index, as the Kinect derives it from depth: body pixels whose reading is still the
  // body's (a flying pixel that took the background's side is not).
  body.create(t.size(), CV_8U);
  for (int y = 0; y < t.rows; ++y) {
    const int* pr = part.ptr<int>(y);
    const float* tr = t.ptr<float>(y);
    const auto* dr = depth.ptr<std::uint16_t>(y);
    auto* out = body.ptr<std::uint8_t>(y);
    for (int x = 0; x < t.cols; ++x)
      out[x] = pr[x] >= 0 && dr[x] > 0 && std::fabs(0.001f * dr[x] - tr[x]) < 0.2f ? 255 : 0;
  }
  // Colour: the lit room, then the bodies shaded by the room's light.
  cv::Mat tc = colour_grid_.room_t.clone(), pc;
  cast_bodies(colour_grid_, figures, true, tc, pc);
  cv::Mat lit = room_rgb_.clone();
  const cv::Vec3d lc = view_.rotation * cv::Vec3d(room_.light.x, room_.light.y, room_.light.z);
  const P3 light_cam(lc[0], lc[1], lc[2]);
  for (int v = 0; v < lit.rows; ++v) {
    const int* pr = pc.ptr<int>(v);
    const float* tr = tc.ptr<float>(v);
    auto* out = lit.ptr<cv::Vec3f>(v);
    for (int u = 0; u < lit.cols; ++u) {
      if (pr[u] < 0) continue;
      const BodyFigure& f = figures[static_cast<std::size_t>(pr[u] / 256)];
      const BodyPart& p = f.parts[static_cast<std::size_t>(pr[u] % 256)];
      const cv::Point3f& d = colour_grid_.rays[static_cast<std::size_t>(v * lit.cols + u)];
      const P3 q = P3(d.x, d.y, d.z) * static_cast<double>(tr[u]);
      const P3 ba = p.b - p.a;
      const double len = std::sqrt(ba.dot(ba));
      const P3 axis = len > 1e-9 ? ba * (1.0 / len) : P3(0, 1, 0);
      const double along = std::clamp((q - p.a).dot(axis), 0.0, len);
      const P3 radial = unit(q - (p.a + axis * along));
      P3 ref = unit(f.forward - axis * f.forward.dot(axis));
      if (std::fabs(f.forward.dot(axis)) > 0.95) ref = unit(P3(0, 1, 0) - axis * axis.y);
      const double around = p.radius * std::atan2(radial.dot(axis.cross(ref)), radial.dot(ref));
      const cv::Vec3f albedo = surface_albedo(*f.look, p.surface, along, around);
      const double diffuse = std::max(0.0, radial.dot(light_cam));
      const double facing_cam = std::max(0.0, -radial.dot(unit(q)));  // softens the silhouette's rim
      out[u] =
          albedo * static_cast<float>((room_.ambient + (1 - room_.ambient) * diffuse) * (0.75 + 0.25 * facing_cam));
    }
  }
  // The frame's light: a global level and a soft horizontal sweep.
  cv::Mat gain(1, lit.cols, CV_32FC3);
  for (int x = 0; x < lit.cols; ++x) {
    const float g =
        static_cast<float>(light.level * (1.0 + light.sweep * std::sin(2 * M_PI * x / lit.cols + light.phase)));
    gain.at<cv::Vec3f>(x) = {g, g, g};
  }
  for (int y = 0; y < lit.rows; ++y) {
    cv::Mat row = lit.row(y);
    cv::multiply(row, gain, row);
  }
  lit.convertTo(rgb, CV_8UC3);
}

}  // namespace timclr::synth
