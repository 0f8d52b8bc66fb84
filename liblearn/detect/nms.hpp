#pragma once
// Non-maximum suppression (libtorch 1.13 has none) and the step from decoded predictions to
// per-image detections, on tensors: the tensor form of liblearn/deploy/postprocess.hpp's. Boxes are x1, y1, x2, y2; IoU
// as torchvision.ops.box_iou computes it (no +1), and a box is suppressed when its IoU with a kept box of the same
// class is strictly greater than the threshold (torchvision.ops.nms). Candidates are visited by score, descending, ties
// in input order (a stable sort), so the result is deterministic.
#include <cstdint>
#include <vector>

#include <torch/torch.h>

#include "liblearn/deploy/postprocess.hpp"

namespace timclr::learn {

// Indices (int64 [M]) of the kept boxes of `boxes` [N, 4] (float, CPU or any device), in the
// order visited (score descending, ties by index). `classes` [N] int64: boxes of different
// classes never suppress each other; undefined = one class.
torch::Tensor nms(const torch::Tensor& boxes, const torch::Tensor& scores, double iou_threshold,
                  const torch::Tensor& classes = {});

// The presets and the detection type are the deploy library's (one rule for every backend).
using NmsConfig = deploy::NmsConfig;
using Detection = deploy::NetworkDetection;  // input pixels, score, class index

// One image's decoded rows [N, 5 + C] (cx, cy, w, h, objectness, class probabilities; see
// decode()) to detections: every (row, class) with objectness × class probability above the
// threshold is a candidate (a row may give several classes), the `pre_nms` best are kept, NMS
// per class, the `max_detections` best returned by descending score.
std::vector<Detection> select_detections(const torch::Tensor& rows, const NmsConfig& config);

}  // namespace timclr::learn
