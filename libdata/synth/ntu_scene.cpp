#include "libdata/synth/ntu_scene.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <opencv2/imgproc.hpp>

namespace timclr::synth {

namespace {

using namespace kinect;

cv::Point3d along(const cv::Point3d& from, double length, double angle, double dz = 0) {
  // angle 0 points straight down; positive swings towards +x.
  return {from.x + length * std::sin(angle), from.y - length * std::cos(angle), from.z + dz};
}

constexpr int kShift = 4;  // sub-pixel bits for OpenCV drawing
cv::Point fixed(const cv::Point2d& p) { return {cvRound(p.x * (1 << kShift)), cvRound(p.y * (1 << kShift))}; }

}  // namespace

const std::vector<std::pair<int, int>>& kinect_bones() {
  static const std::vector<std::pair<int, int>> bones = {{kSpineBase, kSpineMid},
                                                         {kSpineMid, kSpineShoulder},
                                                         {kSpineShoulder, kNeck},
                                                         {kNeck, kHead},
                                                         {kSpineShoulder, kShoulderL},
                                                         {kShoulderL, kElbowL},
                                                         {kElbowL, kWristL},
                                                         {kWristL, kHandL},
                                                         {kHandL, kHandTipL},
                                                         {kWristL, kThumbL},
                                                         {kSpineShoulder, kShoulderR},
                                                         {kShoulderR, kElbowR},
                                                         {kElbowR, kWristR},
                                                         {kWristR, kHandR},
                                                         {kHandR, kHandTipR},
                                                         {kWristR, kThumbR},
                                                         {kSpineBase, kHipL},
                                                         {kHipL, kKneeL},
                                                         {kKneeL, kAnkleL},
                                                         {kAnkleL, kFootL},
                                                         {kSpineBase, kHipR},
                                                         {kHipR, kKneeR},
                                                         {kKneeR, kAnkleR},
                                                         {kAnkleR, kFootR}};
  return bones;
}

Pose pose_at(const FigureMotion& m, double t) {
  const double h = m.height / 1.7;  // proportions of a 1.7 m person
  const double swing = std::sin(2 * M_PI * m.frequency * t + m.phase);
  Pose p;
  p[kSpineBase] = {m.x0 + m.vx * t, -0.05 * h, m.z};
  p[kSpineMid] = p[kSpineBase] + cv::Point3d(0, 0.25 * h, 0);
  p[kSpineShoulder] = p[kSpineBase] + cv::Point3d(0, 0.50 * h, 0);
  p[kNeck] = p[kSpineBase] + cv::Point3d(0, 0.57 * h, 0);
  p[kHead] = p[kSpineBase] + cv::Point3d(0, 0.70 * h, 0);
  p[kShoulderL] = p[kSpineShoulder] + cv::Point3d(-0.18 * h, -0.02 * h, 0.02);
  p[kShoulderR] = p[kSpineShoulder] + cv::Point3d(0.18 * h, -0.02 * h, 0.02);
  const double arm_l = -0.25 - m.arm_amplitude * (0.5 + 0.5 * swing);
  const double arm_r = 0.25 + m.arm_amplitude * (0.5 - 0.5 * swing);
  p[kElbowL] = along(p[kShoulderL], 0.28 * h, arm_l, -0.05);
  p[kWristL] = along(p[kElbowL], 0.25 * h, arm_l * 1.4, -0.05);
  p[kHandL] = along(p[kWristL], 0.07 * h, arm_l * 1.4);
  p[kHandTipL] = along(p[kHandL], 0.06 * h, arm_l * 1.4);
  p[kThumbL] = along(p[kWristL], 0.05 * h, arm_l * 1.4 + 0.6);
  p[kElbowR] = along(p[kShoulderR], 0.28 * h, arm_r, -0.05);
  p[kWristR] = along(p[kElbowR], 0.25 * h, arm_r * 1.4, -0.05);
  p[kHandR] = along(p[kWristR], 0.07 * h, arm_r * 1.4);
  p[kHandTipR] = along(p[kHandR], 0.06 * h, arm_r * 1.4);
  p[kThumbR] = along(p[kWristR], 0.05 * h, arm_r * 1.4 - 0.6);
  p[kHipL] = p[kSpineBase] + cv::Point3d(-0.09 * h, -0.03 * h, 0);
  p[kHipR] = p[kSpineBase] + cv::Point3d(0.09 * h, -0.03 * h, 0);
  const double leg = m.leg_amplitude * swing;
  p[kKneeL] = along(p[kHipL], 0.42 * h, leg);
  p[kAnkleL] = along(p[kKneeL], 0.40 * h, leg * 0.5);
  p[kFootL] = p[kAnkleL] + cv::Point3d(m.vx >= 0 ? 0.12 * h : -0.12 * h, -0.04 * h, 0);
  p[kKneeR] = along(p[kHipR], 0.42 * h, -leg);
  p[kAnkleR] = along(p[kKneeR], 0.40 * h, -leg * 0.5);
  p[kFootR] = p[kAnkleR] + cv::Point3d(m.vx >= 0 ? 0.12 * h : -0.12 * h, -0.04 * h, 0);
  return p;
}

cv::Mat room_background(cv::Size size, std::uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat background(size, CV_8UC3);
  const int horizon = size.height * 6 / 10;
  for (int y = 0; y < size.height; ++y) {
    const double a = static_cast<double>(y) / size.height;
    const cv::Vec3b c = y < horizon ? cv::Vec3b(cv::saturate_cast<uchar>(150 + 40 * a), 140, 120)
                                    : cv::Vec3b(90, cv::saturate_cast<uchar>(80 + 30 * a), 70);
    background.row(y).setTo(cv::Scalar(c[0], c[1], c[2]));
  }
  for (int i = 0; i < 5; ++i) {
    const int w = rng.uniform(size.width / 12, size.width / 5), hgt = rng.uniform(size.height / 10, size.height / 3);
    const int x = rng.uniform(0, size.width - w), y = rng.uniform(horizon - hgt, horizon + hgt / 3);
    cv::rectangle(background, cv::Rect(x, y, w, hgt),
                  cv::Scalar(rng.uniform(40, 220), rng.uniform(40, 220), rng.uniform(40, 220)), cv::FILLED);
  }
  cv::Mat noise(size, CV_8UC3);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 24);
  cv::add(background, noise, background);
  return background;
}

std::vector<Capsule> figure_capsules(const Pose& pose, const FigureMotion& m) {
  std::vector<Capsule> out;
  for (const auto& [i, j] : kinect_bones()) {
    const bool leg = i >= kHipL && i <= kFootR;
    const bool arm = (i >= kShoulderL && i <= kHandR) || j >= kHandTipL;
    const bool torso = i == kSpineBase || i == kSpineMid;
    const double radius = torso ? 0.15 : (leg ? 0.07 : (arm ? 0.045 : 0.06));
    const std::size_t a = static_cast<std::size_t>(i), b = static_cast<std::size_t>(j);
    out.push_back(
        {pose[a], pose[b], radius, leg ? m.trousers : (arm && j != kHandTipL && j != kHandTipR ? m.shirt : m.skin)});
    if (torso) out.push_back({pose[a], pose[b], radius, m.shirt});
  }
  out.push_back({pose[kHead], pose[kHead] + cv::Point3d(0, 0.001, 0), 0.11, m.skin});
  return out;
}

SceneRenderer::SceneRenderer(const cv::Matx23d& depth_to_color, cv::Size color_size, std::uint64_t background_seed)
    : map_(depth_to_color), size_(color_size), scale_(color_size.width / 1920.0) {
  background_ = room_background(size_, background_seed);
}

cv::Point2d SceneRenderer::depth_to_color(const cv::Point2d& d) const {
  return {map_(0, 0) * d.x + map_(0, 1) * d.y + map_(0, 2), map_(1, 0) * d.x + map_(1, 1) * d.y + map_(1, 2)};
}

void SceneRenderer::render(const std::vector<Pose>& figures, const std::vector<FigureMotion>& motions,
                           const Lighting& light, cv::Mat& rgb, cv::Mat& depth) const {
  background_.copyTo(rgb);
  depth.create(424, 512, CV_16UC1);
  depth.setTo(0);
  const double map_scale = std::sqrt(std::abs(map_(0, 0) * map_(1, 1) - map_(0, 1) * map_(1, 0)));
  std::vector<std::size_t> order(figures.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return figures[a][0].z > figures[b][0].z; });
  for (std::size_t f : order) {
    const Pose& pose = figures[f];
    const FigureMotion& m = motions[f];
    auto draw = [&](const cv::Point3d& a, const cv::Point3d& b, double radius, const cv::Vec3b& colour) {
      const double z = 0.5 * (a.z + b.z);
      const cv::Point2d da = camera_.project(a), db = camera_.project(b);
      const double thick_d = 2 * radius * camera_.fx / z;
      cv::line(depth, fixed(da), fixed(db), cv::Scalar(std::round(z * 1000)), std::max(1, cvRound(thick_d)), cv::LINE_8,
               kShift);
      // Full-HD to output pixels with centres aligned, as sws_scale and register_depth do.
      const cv::Point2d half(0.5, 0.5);
      const cv::Point2d ca = (depth_to_color(da) + half) * scale_ - half,
                        cb = (depth_to_color(db) + half) * scale_ - half;
      cv::line(rgb, fixed(ca), fixed(cb), cv::Scalar(colour[0], colour[1], colour[2]),
               std::max(1, cvRound(thick_d * map_scale * scale_)), cv::LINE_AA, kShift);
    };
    for (const Capsule& c : figure_capsules(pose, m)) draw(c.a, c.b, c.radius, c.colour);
  }
  cv::Mat gain(1, size_.width, CV_32F);
  for (int x = 0; x < size_.width; ++x)
    gain.at<float>(x) =
        static_cast<float>(light.level * (1.0 + light.sweep * std::sin(2 * M_PI * x / size_.width + light.phase)));
  cv::Mat gain3;
  cv::merge(std::vector<cv::Mat>{gain, gain, gain}, gain3);
  for (int y = 0; y < rgb.rows; ++y) {
    cv::Mat row = rgb.row(y);
    cv::multiply(row, gain3, row, 1.0, CV_8UC3);
  }
}

}  // namespace timclr::synth
