#include "libdata/annotations/figure.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace timclr::annotations {

namespace {

// Part layout in fractions of the figure box (u0, v0, u1, v1); the union is the unit square.
struct PartShape {
  const char* name;
  double u0, v0, u1, v1;
};
constexpr PartShape kParts[] = {
    {"head", 0.30, 0.00, 0.70, 0.18}, {"torso", 0.28, 0.18, 0.72, 0.55}, {"arm", 0.08, 0.18, 0.28, 0.48},
    {"arm", 0.72, 0.18, 0.92, 0.48},  {"hand", 0.00, 0.48, 0.18, 0.58},  {"hand", 0.82, 0.48, 1.00, 0.58},
    {"leg", 0.30, 0.55, 0.48, 0.92},  {"leg", 0.52, 0.55, 0.70, 0.92},   {"foot", 0.20, 0.92, 0.48, 1.00},
    {"foot", 0.52, 0.92, 0.80, 1.00},
};

cv::Rect part_box(const cv::Rect& b, const PartShape& s) {
  const int x0 = b.x + static_cast<int>(std::lround(s.u0 * b.width));
  const int x1 = b.x + static_cast<int>(std::lround(s.u1 * b.width));
  const int y0 = b.y + static_cast<int>(std::lround(s.v0 * b.height));
  const int y1 = b.y + static_cast<int>(std::lround(s.v1 * b.height));
  return {x0, y0, std::max(1, x1 - x0), std::max(1, y1 - y0)};
}

void fill_part(cv::Mat& img, const std::string& name, const cv::Rect& r, const cv::Scalar& value) {
  if (name == "head") {
    // A filled ellipse inscribed in the box: a circle when the box is square.
    const cv::Point2f centre(r.x + (r.width - 1) / 2.0f, r.y + (r.height - 1) / 2.0f);
    cv::ellipse(img, cv::RotatedRect(centre, cv::Size2f(r.width - 1.0f, r.height - 1.0f), 0), value, cv::FILLED,
                cv::LINE_8);
    // The ellipse may stop a pixel short of the box edges; mark the extreme rows and columns so
    // the box is exact.
    cv::line(img, {r.x + r.width / 2, r.y}, {r.x + r.width / 2, r.y + r.height - 1}, value, 1);
    cv::line(img, {r.x, r.y + r.height / 2}, {r.x + r.width - 1, r.y + r.height / 2}, value, 1);
  } else {
    cv::rectangle(img, r, value, cv::FILLED);
  }
}

}  // namespace

std::vector<BodyPart> body_parts(const cv::Rect& box) {
  std::vector<BodyPart> parts;
  for (const auto& s : kParts) parts.push_back({s.name, part_box(box, s)});
  return parts;
}

std::vector<Figure> layout_figures(cv::Size size, int count, SplitMix64& rng) {
  std::vector<Figure> figures;
  const int slot_w = size.width / std::max(3, count);  // one slot per figure: they never overlap
  for (int k = 0; k < count; ++k) {
    Figure f;
    const int h = rng.between(size.height * 35 / 100, size.height * 85 / 100);
    const int w = std::min(slot_w - 2, std::max(8, static_cast<int>(h * 0.45)));
    const int x = k * slot_w + rng.between(0, std::max(0, slot_w - w - 1));
    const int y = rng.between(0, size.height - h - 1);
    f.box = {x, y, w, h};
    f.depth_mm = rng.between(1500, 4500);
    f.parts = body_parts(f.box);
    f.colour = cv::Scalar(rng.between(30, 250), rng.between(30, 250), rng.between(30, 250));
    figures.push_back(std::move(f));
  }
  return figures;
}

Scene render_scene(cv::Size size, int count, SplitMix64& rng, bool dim) {
  Scene scene;
  scene.rgb.create(size, CV_8UC3);
  scene.depth.create(size, CV_16UC1);
  // Wall up to the horizon, floor below, getting nearer towards the bottom edge.
  const int horizon = size.height * 2 / 5;
  for (int y = 0; y < size.height; ++y) {
    const auto shade = static_cast<unsigned char>(y < horizon ? 170 : 110 + 40 * (y - horizon) / size.height);
    scene.rgb.row(y).setTo(cv::Scalar(shade, shade - 10, shade - 20));
    const int mm = y < horizon ? 6000 : 6000 - 4500 * (y - horizon) / std::max(1, size.height - horizon);
    scene.depth.row(y).setTo(cv::Scalar(mm));
  }
  // A patch with no reading, as Kinect depth has around glossy surfaces.
  scene.depth(cv::Rect(0, 0, size.width / 10, size.height / 10)).setTo(0);
  scene.figures = layout_figures(size, count, rng);
  for (const auto& f : scene.figures)
    for (const auto& p : f.parts) {
      fill_part(scene.rgb, p.name, p.box, f.colour);
      fill_part(scene.depth, p.name, p.box, cv::Scalar(f.depth_mm));
    }
  if (dim) scene.rgb *= 0.25;
  return scene;
}

cv::Mat depth_jet(const cv::Mat& depth_mm) {
  cv::Mat scaled, jet;
  // 0.5 m (red after inversion) .. 8 m (blue); inverted so that near objects are warm.
  depth_mm.convertTo(scaled, CV_8U, -255.0 / 7500.0, 255.0 + 500.0 * 255.0 / 7500.0);
  cv::applyColorMap(scaled, jet, cv::COLORMAP_JET);
  jet.setTo(cv::Scalar::all(0), depth_mm == 0);
  return jet;
}

}  // namespace timclr::annotations
