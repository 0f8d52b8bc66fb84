#pragma once
// The rooms, camera setups and renderer of `synth ntu`.
//
// A setup (S001-S032) is a room and a camera placement, as in NTU RGB+D: its own camera height
// and subject distance, and three Kinect v2 cameras at -45 (C001), 0 (C002) and +45 degrees
// (C003) around the subject area, all at that height and distance, looking at the subject.
// Every video of a setup is filmed in its room; rooms come from a key space of their own
// (ntu_room_key), disjoint from the rooms of `synth people`, so no target room is seen in
// pretraining.
//
// The renderer ray-casts the room and the bodies through the Kinect's depth camera: depth is the
// full room at each surface's own depth (walls, floor, furniture, the body's curved surface)
// with Kinect defects (holes, flying pixels, noise, quantisation, range limits); colour goes
// through the setup+camera's known depth->colour map, so registration stays checkable.
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "libdata/synth/ntu_body.hpp"
#include "libdata/synth/ntu_scene.hpp"

namespace timclr::synth {

// Where a camera stands and how it looks (room coordinates, see ntu_body.hpp).
struct CameraView {
  int setup = 0, camera = 0;
  double height = 1.2, distance = 3.0;  // metres: above the floor, from the subject area's centre
  double yaw_deg = 0, pitch_deg = 0, roll_deg = 0;
  cv::Point3d position;
  cv::Matx33d rotation;  // rows: the camera's right, up and forward axes in room coordinates
  cv::Point3d to_camera(const cv::Point3d& room) const;  // Kinect camera space (x right, y up, z ahead)
};

// The placement of camera `camera` (1-3) of `setup`, deterministic in (setup, camera, seed).
CameraView camera_view(int setup, int camera, std::uint64_t seed);

// The key a setup's room is drawn from; `synth people` keys its rooms by hash_keys(seed, setup,
// camera), this one by a tag of its own.
std::uint64_t ntu_room_key(int setup, std::uint64_t seed);

// An axis-aligned box (furniture, clutter, a seat) of one colour and texture.
struct RoomBox {
  cv::Point3d lo, hi;
  cv::Vec3f colour;
  int texture = 0;  // 0 plain, 1 wood grain, 2 fabric
};

// A flat rectangle on a wall: a window (bright; glass gives the Kinect no reading), a poster or a
// door. Walls: 0 back (z = back), 1 left (x = -half_width), 2 right (x = +half_width), 3 front.
struct WallDecal {
  int wall = 0;
  double u0 = 0, u1 = 0, v0 = 0, v1 = 0;  // along the wall (x or z) and height, metres
  int kind = 0;                           // 0 window, 1 poster, 2 door
  cv::Vec3f colour, second;
};

struct Room {
  double half_width = 3, front = 4, back = 2, ceiling = 2.8;  // x in [-hw, hw], z in [-front, back]
  cv::Vec3f wall_colour, trim_colour, floor_colour, floor_second, ceiling_colour;
  int wall_pattern = 0;   // 0 plain, 1 wallpaper stripes, 2 wainscot, 3 brick
  int floor_pattern = 0;  // 0 tiles, 1 planks, 2 carpet
  double pattern_scale = 0.3;
  std::vector<RoomBox> boxes;
  std::vector<WallDecal> decals;
  cv::Point3d light;  // unit vector towards the main light
  double ambient = 0.5;
  std::uint64_t key = 0;
};

// The room of `setup` (its cameras, at `camera_view`'s placements, are inside it).
Room ntu_room(int setup, std::uint64_t seed);

// One body to draw: its parts (body_parts) and look.
struct BodyFigure {
  std::vector<BodyPart> parts;
  const PerformerLook* look = nullptr;
  cv::Point3d forward;  // the way it faces (the cloth patterns' reference)
};

// The Kinect's depth defects of one frame, as `synth people` models them (people_effects.hpp).
struct KinectDepthModel {
  double range_max_m = 8.0;     // no reading beyond (and nearer than 0.5 m)
  double noise_mm_at_1m = 1.5;  // Gaussian depth noise, growing with z^2
  bool flying = true, quantise = true;
};

class NtuRenderer {
 public:
  // `depth_to_color` maps depth pixels to FULL-HD colour pixels; colour frames are `color_size`.
  NtuRenderer(const Room& room, const CameraView& view, const cv::Matx23d& depth_to_color, cv::Size color_size);

  // One frame: `rgb` CV_8UC3 RGB at the colour size, `depth` CV_16UC1 512x424 mm of the full
  // room with the Kinect defects, `body` CV_8UC1 512x424 with 255 where a body is the nearest
  // surface (the body-index mask NTU's masked depth is cut with). `key` keys the frame's noise.
  void render(const std::vector<BodyFigure>& figures, const Lighting& light, std::uint64_t key, cv::Mat& rgb,
              cv::Mat& depth, cv::Mat& body) const;

  const DepthCamera& camera() const { return camera_; }
  const CameraView& view() const { return view_; }
  cv::Point2d depth_to_color(const cv::Point2d& depth_px) const;  // full-HD colour pixel

  KinectDepthModel kinect;

 private:
  struct Grid {
    cv::Size size;
    std::vector<cv::Point3f> rays;  // camera-space ray per pixel, z = 1
    cv::Mat room_t;                 // CV_32F: z of the room surface per pixel (0: no reading)
  };
  void cast_bodies(const Grid& grid, const std::vector<BodyFigure>& figures, bool colour, cv::Mat& t,
                   cv::Mat& part) const;
  cv::Rect pixel_box(const Grid& grid, bool colour, const cv::Point3d& a, const cv::Point3d& b, double r) const;

  Room room_;
  CameraView view_;
  cv::Matx23d map_, inverse_;
  cv::Point2d scale_;  // output pixels per full-HD pixel, per axis
  DepthCamera camera_;
  Grid depth_grid_, colour_grid_;
  cv::Mat room_rgb_;  // CV_32FC3 lit room at the colour size
};

}  // namespace timclr::synth
