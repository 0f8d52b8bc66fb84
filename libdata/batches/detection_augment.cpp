#include "libdata/batches/detection_augment.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "libdata/augment/counter_rng.hpp"
#include "libdata/augment/view_transform.hpp"
#include "libdata/core/error.hpp"

namespace timclr::batches {

const std::vector<Setting<DetectionAugmentConfig>>& DetectionAugmentConfig::settings() {
  using C = DetectionAugmentConfig;
  static const std::vector<Setting<C>> rows = {
      setting("size", &C::size, "training side in pixels (a multiple of 16)", between(32, 4096)),
      setting("mosaic", &C::mosaic, "probability that a training image is a 4-image mosaic", between(0, 1)),
      setting("flip", &C::flip, "horizontal flip probability", between(0, 1)),
      setting("scale", &C::scale, "zoom uniform in 1 +- scale", between(0, 1, false, true)),
      setting("translate", &C::translate, "shift uniform in +- translate x size", between(0, 1)),
      setting("hsv-h", &C::hsv_h, "hue gain 1 +- h (RGB only)", between(0, 1)),
      setting("hsv-s", &C::hsv_s, "saturation gain 1 +- s (RGB only)", between(0, 1)),
      setting("hsv-v", &C::hsv_v, "value gain 1 +- v (RGB only)", between(0, 1)),
  };
  return rows;
}
namespace {

constexpr int kPadRgb = 114;

struct Canvas {
  cv::Mat& rgb;
  cv::Mat& depth;
  cv::Mat& mask;  // 255 where a placed image's letterbox content landed
  bool has_depth = false;
};

// The letterbox content of a shard image: the rectangle the writer filled from the source.
cv::Rect content_rect(const shards::DetectionRecord& r) {
  const int side = r.rgb.cols;
  const cv::Rect rect(static_cast<int>(r.letterbox.pad_x), static_cast<int>(r.letterbox.pad_y),
                      static_cast<int>(std::lround(r.source_width * r.letterbox.scale)),
                      static_cast<int>(std::lround(r.source_height * r.letterbox.scale)));
  return rect & cv::Rect(0, 0, side, side);
}

// Warps `r` by `a` into canvas(region). warpAffine maps pixel centres, so the continuous
// transform X' = sX + t becomes i' = s i + (t + s / 2 - 1 / 2) on pixel indices.
void place(const shards::DetectionRecord& r, const AxisAffine& a, const cv::Rect& region, Canvas& canvas) {
  if (region.area() <= 0) return;
  const cv::Matx23d m(a.sx, 0, a.tx + 0.5 * a.sx - 0.5 - region.x, 0, a.sy, a.ty + 0.5 * a.sy - 0.5 - region.y);
  cv::Mat rgb = canvas.rgb(region), depth = canvas.depth(region), mask = canvas.mask(region);
  cv::warpAffine(r.rgb, rgb, m, region.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(kPadRgb));
  if (r.depth.empty()) {
    depth.setTo(0);
  } else {
    cv::warpAffine(r.depth, depth, m, region.size(), cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(0));
    canvas.has_depth = true;
  }
  thread_local cv::Mat content;  // per worker: large Mats freed per image cost a page fault each
  content.create(r.rgb.size(), CV_8UC1);
  content.setTo(0);
  content(content_rect(r)).setTo(255);
  cv::warpAffine(content, mask, m, region.size(), cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(0));
}

int class_index(const shards::DetectionSource& source, const shards::DetectionRecord& r, int category) {
  const auto& ids = source.category_ids();
  const auto it = std::find(ids.begin(), ids.end(), category);
  if (it == ids.end()) fail(r.where + ": category id " + std::to_string(category) + " is not in the shards' list");
  return static_cast<int>(it - ids.begin());
}

void add_boxes(const shards::DetectionSource& source, const shards::DetectionRecord& r, const AxisAffine& a,
               const cv::Rect& region, const DetectionAugmentConfig& config, AugmentedDetection& out) {
  for (std::size_t b = 0; b < r.boxes.size(); ++b) {
    if (b < r.crowd.size() && r.crowd[b] != 0) continue;  // crowd regions are not targets (YOLOv5 drops them)
    if (const auto box = transform_box(r.boxes[b], a, region, config)) {
      out.boxes.push_back(*box);
      out.classes.push_back(class_index(source, r, r.categories[b]));
    }
  }
}

// Flip and zoom of one placed image; the shard side `in` maps to `out_side` before the zoom.
AxisAffine draw_scale_flip(augment::CounterRng& rng, const DetectionAugmentConfig& c, double in, double out_side) {
  const bool flip = rng.bernoulli(c.flip);
  const double s = rng.uniform(1 - c.scale, 1 + c.scale) * out_side / in;
  return {flip ? -s : s, 0, s, 0};
}

void hsv_jitter(augment::CounterRng& rng, const DetectionAugmentConfig& c, Canvas& canvas) {
  const double gh = rng.uniform(1 - c.hsv_h, 1 + c.hsv_h), gs = rng.uniform(1 - c.hsv_s, 1 + c.hsv_s),
               gv = rng.uniform(1 - c.hsv_v, 1 + c.hsv_v);
  if (gh == 1 && gs == 1 && gv == 1) return;
  cv::Mat lut(1, 256, CV_8UC3);
  for (int x = 0; x < 256; ++x) {
    lut.at<cv::Vec3b>(0, x) = {static_cast<uchar>(static_cast<int>(x * gh) % 180), cv::saturate_cast<uchar>(x * gs),
                               cv::saturate_cast<uchar>(x * gv)};
  }
  thread_local cv::Mat hsv;
  cv::cvtColor(canvas.rgb, hsv, cv::COLOR_RGB2HSV);
  cv::LUT(hsv, lut, hsv);
  cv::cvtColor(hsv, canvas.rgb, cv::COLOR_HSV2RGB);
}

}  // namespace

std::optional<std::array<float, 4>> transform_box(const std::array<float, 4>& box, const AxisAffine& a,
                                                  const cv::Rect& region, const DetectionAugmentConfig& config) {
  double x0 = a.sx * box[0] + a.tx, x1 = a.sx * (box[0] + box[2]) + a.tx;
  double y0 = a.sy * box[1] + a.ty, y1 = a.sy * (box[1] + box[3]) + a.ty;
  if (x0 > x1) std::swap(x0, x1);
  if (y0 > y1) std::swap(y0, y1);
  const double area = (x1 - x0) * (y1 - y0);
  const double cx0 = std::max<double>(x0, region.x), cx1 = std::min<double>(x1, region.x + region.width);
  const double cy0 = std::max<double>(y0, region.y), cy1 = std::min<double>(y1, region.y + region.height);
  const double w = cx1 - cx0, h = cy1 - cy0;
  if (w < config.min_box_side || h < config.min_box_side) return std::nullopt;
  if (w * h < config.min_box_visible * area) return std::nullopt;
  return std::array<float, 4>{static_cast<float>(cx0), static_cast<float>(cy0), static_cast<float>(w),
                              static_cast<float>(h)};
}

AugmentedDetection augment_detection(const shards::DetectionSource& source, std::size_t image, std::uint64_t seed,
                                     std::uint64_t epoch, const DetectionAugmentConfig& config) {
  AugmentedDetection out;
  augment_detection_into(source, image, seed, epoch, config, out);
  return out;
}

void augment_detection_into(const shards::DetectionSource& source, std::size_t image, std::uint64_t seed,
                            std::uint64_t epoch, const DetectionAugmentConfig& c, AugmentedDetection& out) {
  augment::CounterRng rng({seed, epoch, image, 0});
  const int side = c.size;
  const double in = source.image_size();
  thread_local cv::Mat mask;
  out.rgb.create(side, side, CV_8UC3);
  out.rgb.setTo(cv::Scalar::all(kPadRgb));
  out.depth.create(side, side, CV_16UC1);
  out.depth.setTo(0);
  mask.create(side, side, CV_8UC1);
  mask.setTo(0);
  Canvas canvas_planes{out.rgb, out.depth, mask};
  out.boxes.clear();
  out.classes.clear();
  const shards::DetectionRecord first = source.read(image);
  out.image_id = first.image_id;
  const cv::Rect whole(0, 0, side, side);
  if (c.mosaic > 0 && rng.bernoulli(c.mosaic)) {
    // YOLOv5's load_mosaic at true scale: four images at full size (the shard side maps to S,
    // as a single image's does) on a 2S x 2S canvas around a centre (xc, yc) drawn in
    // [S/2, 3S/2], each tile's letterbox content touching the centre with its inner corner and
    // clipped to its quadrant and to the canvas; then one zoom z and shift about the canvas
    // centre crop it back to S (its random_perspective with border -S/2). Objects keep their
    // size x z, as in a single image. Tile 0 (top left) is the image itself.
    const double canvas = 2.0 * side;
    const double xc = std::round(rng.uniform(0.5, 1.5) * side), yc = std::round(rng.uniform(0.5, 1.5) * side);
    const double z = rng.uniform(1 - c.scale, 1 + c.scale);
    const double ox = side / 2.0 + rng.uniform(-c.translate, c.translate) * side - z * side;
    const double oy = side / 2.0 + rng.uniform(-c.translate, c.translate) * side - z * side;
    // Canvas -> output: X = z X_canvas + o. Region edges are whole output pixels.
    const auto edge = [side](double v) {
      return static_cast<int>(std::clamp(std::round(v), 0.0, static_cast<double>(side)));
    };
    const auto px = [&](double x) { return edge(z * x + ox); };
    const auto py = [&](double y) { return edge(z * y + oy); };
    const int x0 = px(0), x1 = px(xc), x2 = px(canvas), y0 = py(0), y1 = py(yc), y2 = py(canvas);
    const cv::Rect quadrant[4] = {
        {x0, y0, x1 - x0, y1 - y0}, {x1, y0, x2 - x1, y1 - y0}, {x0, y1, x1 - x0, y2 - y1}, {x1, y1, x2 - x1, y2 - y1}};
    const double full = side / in;  // shard pixels -> full-size canvas pixels
    for (int k = 0; k < 4; ++k) {
      const shards::DetectionRecord other = k == 0 ? shards::DetectionRecord{} : source.read(rng.scaled(source.size()));
      const shards::DetectionRecord& r = k == 0 ? first : other;
      const bool flip = rng.bernoulli(c.flip);
      const double sx = flip ? -full : full;
      const cv::Rect content = content_rect(r);
      const double lo = std::min(sx * content.x, sx * (content.x + content.width));
      const double hi = std::max(sx * content.x, sx * (content.x + content.width));
      // On the canvas: X_canvas = sx X + tx, the content's inner corner at the centre.
      const double tx = (k % 2 == 0) ? xc - hi : xc - lo;
      const double ty = (k < 2) ? yc - full * (content.y + content.height) : yc - full * content.y;
      const AxisAffine a{z * sx, z * tx + ox, z * full, z * ty + oy};
      place(r, a, quadrant[k], canvas_planes);
      add_boxes(source, r, a, quadrant[k], c, out);
    }
  } else {
    AxisAffine a = draw_scale_flip(rng, c, in, side);
    const double shift_x = rng.uniform(-c.translate, c.translate) * side;
    const double shift_y = rng.uniform(-c.translate, c.translate) * side;
    a.tx = side / 2.0 + shift_x - a.sx * in / 2;
    a.ty = side / 2.0 + shift_y - a.sy * in / 2;
    place(first, a, whole, canvas_planes);
    add_boxes(source, first, a, whole, c, out);
  }
  hsv_jitter(rng, c, canvas_planes);
  // Letterbox-aware: whatever bilinear resampling and the gains did, padding stays padding.
  thread_local cv::Mat padding;
  cv::bitwise_not(canvas_planes.mask, padding);
  canvas_planes.rgb.setTo(cv::Scalar::all(kPadRgb), padding);
  canvas_planes.depth.setTo(0, padding);
  out.has_depth = canvas_planes.has_depth;
}

void normalize_detection_rgb(const cv::Mat& rgb, const DetectionAugmentConfig& config, float* out) {
  augment::normalize_rgb(rgb, out, config.rgb_mean.data(), config.rgb_std.data());
}

}  // namespace timclr::batches
