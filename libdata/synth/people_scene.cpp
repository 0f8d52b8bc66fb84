#include "libdata/synth/people_scene.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <opencv2/imgproc.hpp>

namespace timclr::synth {

namespace {

constexpr int kShift = 4;  // sub-pixel bits for OpenCV drawing

cv::Point fixed(const cv::Point2d& p, cv::Point origin) {
  return {cvRound((p.x - origin.x) * (1 << kShift)), cvRound((p.y - origin.y) * (1 << kShift))};
}

double mean_z(const Primitive& p) {
  if (p.polygon.empty()) return 0.5 * (p.capsule.a.z + p.capsule.b.z);
  double z = 0;
  for (const auto& q : p.polygon) z += q.z;
  return z / static_cast<double>(p.polygon.size());
}

int thickness(const PeopleCamera& cam, const Primitive& p) {
  return std::max(1, cvRound(2 * p.capsule.radius * cam.pixels_per_metre(mean_z(p))));
}

// Draws `p` into `img` (whose pixel (0,0) is image pixel `origin`) with `value`.
void draw(cv::Mat& img, const PeopleCamera& cam, const Primitive& p, const cv::Scalar& value, cv::Point origin) {
  if (p.polygon.empty()) {
    cv::line(img, fixed(cam.project(p.capsule.a), origin), fixed(cam.project(p.capsule.b), origin), value,
             thickness(cam, p), cv::LINE_8, kShift);
    return;
  }
  std::vector<cv::Point> corners;
  for (const auto& q : p.polygon) corners.push_back(fixed(cam.project(q), origin));
  cv::fillConvexPoly(img, corners, value, cv::LINE_8, kShift);
}

cv::Rect2d extent(const PeopleCamera& cam, const Primitive& p) {
  std::vector<cv::Point2d> pts;
  double pad = 2;
  if (p.polygon.empty()) {
    pts = {cam.project(p.capsule.a), cam.project(p.capsule.b)};
    pad += thickness(cam, p) / 2.0 + 1;
  } else {
    for (const auto& q : p.polygon) pts.push_back(cam.project(q));
  }
  double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
  for (const auto& q : pts)
    x0 = std::min(x0, q.x), y0 = std::min(y0, q.y), x1 = std::max(x1, q.x), y1 = std::max(y1, q.y);
  return {x0 - pad, y0 - pad, x1 - x0 + 2 * pad, y1 - y0 + 2 * pad};
}

}  // namespace

PeopleCamera::PeopleCamera(const cv::Matx23d& depth_to_color, cv::Size size, double camera_height_m, double wall_z_m)
    : map_(depth_to_color),
      size_(size),
      scale_(size.width / 1920.0),
      map_scale_(std::sqrt(std::abs(map_(0, 0) * map_(1, 1) - map_(0, 1) * map_(1, 0)))),
      height_(camera_height_m),
      wall_z_(wall_z_m) {
  cv::invertAffineTransform(map_, inverse_);
}

cv::Point2d PeopleCamera::project(const cv::Point3d& p) const {
  const cv::Point2d d = camera_.project(p);
  const cv::Point2d c(map_(0, 0) * d.x + map_(0, 1) * d.y + map_(0, 2),
                      map_(1, 0) * d.x + map_(1, 1) * d.y + map_(1, 2));
  return (c + cv::Point2d(0.5, 0.5)) * scale_ - cv::Point2d(0.5, 0.5);
}

double PeopleCamera::pixels_per_metre(double z) const { return camera_.fx / z * map_scale_ * scale_; }

std::pair<double, double> PeopleCamera::visible_x(double z) const {
  auto x_at = [&](double u) {
    const double cx = (u + 0.5) / scale_ - 0.5, cy = (size_.height / 2.0 + 0.5) / scale_ - 0.5;
    const double dx = inverse_(0, 0) * cx + inverse_(0, 1) * cy + inverse_(0, 2);
    return (dx - camera_.cx) * z / camera_.fx;
  };
  return {x_at(0), x_at(size_.width - 1)};
}

double PeopleCamera::ray_y(double v) const {
  const double cx = (size_.width / 2.0 + 0.5) / scale_ - 0.5, cy = (v + 0.5) / scale_ - 0.5;
  const double dy = inverse_(1, 0) * cx + inverse_(1, 1) * cy + inverse_(1, 2);
  return -(dy - camera_.cy) / camera_.fy;
}

cv::Mat PeopleCamera::room_depth() const {
  cv::Mat depth(size_, CV_16UC1);
  for (int v = 0; v < size_.height; ++v) {
    auto* row = depth.ptr<std::uint16_t>(v);
    for (int u = 0; u < size_.width; ++u) {
      const double cx = (u + 0.5) / scale_ - 0.5, cy = (v + 0.5) / scale_ - 0.5;
      const double dy = inverse_(1, 0) * cx + inverse_(1, 1) * cy + inverse_(1, 2);
      const double ray_y = -(dy - camera_.cy) / camera_.fy;  // y of the ray at z = 1
      double z = wall_z_;
      if (ray_y < 0) z = std::min(z, height_ / -ray_y);
      row[u] = static_cast<std::uint16_t>(std::lround(z * 1000));
    }
  }
  return depth;
}

RenderedScene render_people_scene(const PeopleCamera& cam, const cv::Mat& room_rgb, const cv::Mat& room_depth,
                                  const std::vector<Primitive>& primitives) {
  RenderedScene s;
  room_rgb.copyTo(s.rgb);
  room_depth.copyTo(s.depth);
  s.mask = cv::Mat::zeros(cam.size(), CV_16UC1);
  std::vector<std::size_t> order(primitives.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return mean_z(primitives[a]) > mean_z(primitives[b]); });
  for (std::size_t k : order) {
    const Primitive& p = primitives[k];
    const cv::Vec3b& c = p.capsule.colour;
    if (p.rgb) draw(s.rgb, cam, p, cv::Scalar(c[0], c[1], c[2]), {});
    if (p.depth) draw(s.depth, cam, p, cv::Scalar(std::round(mean_z(p) * 1000)), {});
    if (p.mask) draw(s.mask, cam, p, cv::Scalar(p.instance), {});
  }
  return s;
}

Silhouette silhouette(const PeopleCamera& cam, const std::vector<Primitive>& primitives, int instance) {
  Silhouette out;
  cv::Rect2d box;
  bool any = false;
  for (const auto& p : primitives)
    if (p.instance == instance && p.mask) box = any ? (box | extent(cam, p)) : extent(cam, p), any = true;
  if (!any) return out;
  const cv::Rect canvas_rect(cvFloor(box.x), cvFloor(box.y), cvCeil(box.width) + 1, cvCeil(box.height) + 1);
  cv::Mat canvas = cv::Mat::zeros(canvas_rect.size(), CV_8UC1);
  for (const auto& p : primitives)
    if (p.instance == instance && p.mask) draw(canvas, cam, p, cv::Scalar(255), canvas_rect.tl());
  out.full = cv::countNonZero(canvas);
  out.roi = canvas_rect & cv::Rect({0, 0}, cam.size());
  if (out.roi.area() > 0) {
    out.inside = canvas(out.roi - canvas_rect.tl()).clone();
    out.in_frame = cv::countNonZero(out.inside);
  }
  return out;
}

}  // namespace timclr::synth
