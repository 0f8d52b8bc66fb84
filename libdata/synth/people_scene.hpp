#pragma once
// The renderer of the people set: solid primitives (the figures' capsules, mobility aids,
// furniture, distractors) drawn far to near into RGB, registered depth (millimetres, on the RGB
// grid) and an instance-id mask, through the camera model and depth->colour map of `synth ntu`.
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "libdata/synth/ntu_scene.hpp"

namespace timclr::synth {

// Instance ids in the mask: people 1.., furniture from kFurnitureId, distractors from
// kDistractorId, 0 = room.
constexpr int kFurnitureId = 1000, kDistractorId = 2000;

// One primitive. A capsule when `polygon` is empty, else a flat polygon (camera-space corners,
// drawn at their mean depth). Each output it draws into is chosen separately, so that a
// distractor can look like a person in RGB and like something else in depth.
struct Primitive {
  Capsule capsule;
  std::vector<cv::Point3d> polygon;
  int instance = 0;  // mask id written where it draws into the mask
  bool rgb = true, depth = true, mask = true;
};

// What a camera sees of the room: the projection chain (3D -> depth pixel -> full-HD colour pixel
// -> output pixel) and the room's wall and floor planes.
class PeopleCamera {
 public:
  PeopleCamera(const cv::Matx23d& depth_to_color, cv::Size size, double camera_height_m, double wall_z_m);
  cv::Point2d project(const cv::Point3d& p) const;  // output pixel (centre-aligned scaling)
  double pixels_per_metre(double z) const;          // output pixels per metre at depth z
  // x range (metres) at depth `z` whose projections fall inside the image.
  std::pair<double, double> visible_x(double z) const;
  // y (metres, camera space) at z = 1 of the ray through output row `v`, image centre column.
  double ray_y(double v) const;
  double floor_y() const { return -height_; }
  double wall_z() const { return wall_z_; }
  cv::Size size() const { return size_; }
  // Depth (mm) of the empty room on the output grid: the nearer of wall and floor per pixel.
  cv::Mat room_depth() const;

 private:
  DepthCamera camera_;
  cv::Matx23d map_, inverse_;
  cv::Size size_;
  double scale_, map_scale_, height_, wall_z_;
};

struct RenderedScene {
  cv::Mat rgb;    // CV_8UC3, RGB order
  cv::Mat depth;  // CV_16UC1 mm
  cv::Mat mask;   // CV_16UC1 instance ids
};

// Draws `primitives` (sorted far to near by mean depth, ties in the given order) over `room_rgb`
// and `room_depth`.
RenderedScene render_people_scene(const PeopleCamera& camera, const cv::Mat& room_rgb, const cv::Mat& room_depth,
                                  const std::vector<Primitive>& primitives);

// The silhouette of one instance alone (its mask-drawing primitives, nothing in front): the
// pixel count of the whole silhouette, also beyond the image borders, and of its part inside
// the image; `inside` (CV_8UC1, image size) marks the inside part when given.
struct Silhouette {
  std::int64_t full = 0, in_frame = 0;
  cv::Rect roi;    // image rectangle holding the in-frame part
  cv::Mat inside;  // CV_8UC1 of roi.size(): 255 on the silhouette
};
Silhouette silhouette(const PeopleCamera& camera, const std::vector<Primitive>& primitives, int instance);

}  // namespace timclr::synth
