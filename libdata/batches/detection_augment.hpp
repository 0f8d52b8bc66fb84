#pragma once
// Detection augmentation of one image (or a 4-image mosaic) from a DetectionSource into an
// S x S canvas, with its boxes. Steps, all drawn from the counter stream (seed, epoch, image, 0)
// so the result depends on nothing else (not thread count, not order):
//   geometric: horizontal flip, zoom, shift (one axis-aligned affine per placed image). A mosaic
//     is YOLOv5's at true scale: the image and three others drawn uniformly from the whole
//     source, each at full size (as a single image) on a 2S x 2S canvas around a random centre
//     in [S/2, 3S/2], inner content corners at the centre, each clipped to its quadrant and to
//     the canvas; one zoom and shift about the canvas centre then crop it back to S, so objects
//     keep the size they have in a single image (x the zoom). RGB is resampled
//     bilinearly, depth and the content mask nearest-neighbour, so depth values are always values
//     of the input (or 0) and never interpolated across an edge. Pixels outside the placed images'
//     letterbox content are padding: 114 grey in RGB, 0 in depth, whatever the steps did.
//   photometric (RGB only, content pixels only): YOLO-style HSV gains, hue rotation modulo 180.
//   boxes: mapped by the same affine, clipped to the placement's region, then dropped by the
//     tiny-box rule below. COCO crowd regions (DetectionRecord::crowd) are never targets.
// Coordinates are continuous pixel coordinates (the left edge of pixel 0 is x = 0), so a box
// and the pixels it covers move together exactly.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "libdata/core/options.hpp"
#include "libdata/shards/detection_shard_reader.hpp"

namespace timclr::batches {

struct DetectionAugmentConfig {
  int size = 416;          // S, the output side
  double flip = 0.5;       // probability of a horizontal flip (per placed image)
  double scale = 0.5;      // zoom factor uniform in [1 - scale, 1 + scale] (YOLOv5's 0.5)
  double translate = 0.1;  // shift uniform in +-translate * S on each axis
  double hsv_h = 0.015;    // hue gain uniform in 1 +- hsv_h (YOLOv5's defaults)
  double hsv_s = 0.7;      // saturation gain uniform in 1 +- hsv_s
  double hsv_v = 0.4;      // value gain uniform in 1 +- hsv_v
  double mosaic = 0.5;     // probability that an image becomes a mosaic of itself and 3 others
  // Tiny-box rule: after clipping a box is dropped when its width or height is below
  // min_box_side pixels, or when less than min_box_visible of its transformed area is left.
  float min_box_side = 2.0f;
  double min_box_visible = 0.2;
  // RGB normalisation, on values already divided by 255: (v / 255 - mean) / std. The default is
  // the YOLO convention (plain [0, 1], no ImageNet statistics); set ImageNet's for a backbone
  // that expects them.
  std::array<float, 3> rgb_mean{0.0f, 0.0f, 0.0f};
  std::array<float, 3> rgb_std{1.0f, 1.0f, 1.0f};

  // What a user sets (--size, --mosaic, --flip, --scale, --translate, --hsv-h/s/v), declared
  // here once for timclr finetune; the tiny-box rule and the normalisation are fixed.
  static const std::vector<Setting<DetectionAugmentConfig>>& settings();
};

// out = s * in + t on each axis, in continuous pixel coordinates; sx < 0 is a horizontal flip.
struct AxisAffine {
  double sx = 1, tx = 0, sy = 1, ty = 0;
};

// The box (x, y, w, h) mapped by `a`, clipped to `region`, or nullopt when the tiny-box rule of
// `config` drops it.
std::optional<std::array<float, 4>> transform_box(const std::array<float, 4>& box, const AxisAffine& a,
                                                  const cv::Rect& region, const DetectionAugmentConfig& config);

struct AugmentedDetection {
  cv::Mat rgb;                              // CV_8UC3 RGB, S x S
  cv::Mat depth;                            // CV_16UC1 mm, S x S (all 0 when no placed image has depth)
  bool has_depth = false;                   // at least one placed image had a depth plane
  int image_id = 0;                         // dataset id of the image itself (mosaic: of its first tile)
  std::vector<std::array<float, 4>> boxes;  // x, y, w, h in output pixels
  std::vector<int> classes;                 // class index: position in source.category_ids()
};

// Image `image` of `source` augmented for `epoch`. DataError from a read names the shard image;
// DataError on a category id the source does not list.
AugmentedDetection augment_detection(const shards::DetectionSource& source, std::size_t image, std::uint64_t seed,
                                     std::uint64_t epoch, const DetectionAugmentConfig& config);
// The same into `out`, reusing its buffers (a worker keeping one AugmentedDetection allocates no
// S x S plane per image).
void augment_detection_into(const shards::DetectionSource& source, std::size_t image, std::uint64_t seed,
                            std::uint64_t epoch, const DetectionAugmentConfig& config, AugmentedDetection& out);

// Writes rgb as CHW float32 ((v / 255 - mean) / std) into out[3 * S * S].
void normalize_detection_rgb(const cv::Mat& rgb, const DetectionAugmentConfig& config, float* out);

}  // namespace timclr::batches
