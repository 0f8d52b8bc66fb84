#pragma once
// From a detector's raw head maps to detections, in plain C++ (no libtorch, no OpenCV), so that
// every backend (libtorch, OpenCV DNN) and the training side's evaluation share one rule
// (schemas/detector-export.md, `output`):
//   decode      centre (2 σ(t_xy) − 0.5 + cell) × stride, size (2 σ(t_wh))² × anchor,
//               objectness and class probabilities σ
//   candidates  every (box, class) whose objectness × class probability is above the score
//               threshold, visited row by row (a row may give several classes); the `pre_nms`
//               best kept (a stable sort: ties keep their order)
//   NMS         per class, torchvision's rule: IoU without +1, a box suppressed when its IoU with
//               a kept box of its class is strictly above the threshold; candidates by score,
//               descending, ties in input order; then the `max_detections` best
#include <array>
#include <cstdint>
#include <vector>

namespace timclr::deploy {

struct NmsConfig {
  double score_threshold = 0.001;
  double iou_threshold = 0.65;
  std::int64_t max_detections = 100;  // per image, after NMS
  std::int64_t pre_nms = 30000;       // candidates kept by score before NMS
  // Presets: evaluation (pycocotools-style, 0.001 / 0.65 / 100) and detection (0.25 / 0.45).
  static NmsConfig evaluation() { return {}; }
  static NmsConfig detection() { return {0.25, 0.45, 300, 30000}; }
};

// A detection in the network's input pixels (the letterboxed square).
struct NetworkDetection {
  float x1 = 0, y1 = 0, x2 = 0, y2 = 0;
  float score = 0;  // objectness × class probability
  int cls = 0;      // class index
};

// Indices of the kept boxes among `n` boxes (x1, y1, x2, y2, row-major), in the order visited.
// `classes` (n values) may be null: one class.
std::vector<std::int64_t> nms(const float* boxes, const float* scores, const std::int64_t* classes, std::int64_t n,
                              double iou_threshold);

// One image's decoded rows (`n` rows of 5 + `classes` floats: cx, cy, w, h, objectness, class
// probabilities) to its detections.
std::vector<NetworkDetection> select_detections(const float* rows, std::int64_t n, std::int64_t classes,
                                                const NmsConfig& config);

// One image's head map of one stride: [anchors_per_scale × (5 + classes), height, width] raw
// logits, channel a (5 + classes) + k for anchor a and field k (the ONNX graph's layout).
struct HeadMap {
  const float* data = nullptr;
  int height = 0, width = 0, stride = 0;
};

// The rows of select_detections from one image's maps (in stride order): per map, anchor-major,
// then y, then x. `anchors`: anchors_per_scale per map, map by map, (w, h) in input pixels.
std::vector<float> decode(const std::vector<HeadMap>& maps, const std::vector<std::array<float, 2>>& anchors,
                          int anchors_per_scale, std::int64_t classes);

}  // namespace timclr::deploy
