#pragma once
// YOLOv4's training targets and loss for MYOLOv4's two scales, and the box decoding shared by
// training, evaluation and detection. Every default below is the one `timclr finetune` uses.
//
// Boxes in: a batch's [K, 6] rows (batch index, class index, cx, cy, w, h) in input pixels
// (libdata/batches/detection_batches.hpp).
//
// Assignment: a box may take every one of the 6 anchors whose width/height IoU with it (both
// centred) exceeds `anchor_iou` (YOLOv4's iou_thresh 0.213), and always takes its best anchor;
// an anchor is never taken when the box is more than 4x larger or smaller on an axis than it,
// because (2σ)² caps a prediction at 4x its anchor (YOLOv5's rule). On its anchor's scale the
// box goes to the cell holding its centre and, with `neighbour_cells`, also to the nearer
// horizontal and the nearer vertical neighbour cell (the 2σ − 0.5 centre reaches -0.5..1.5).
//
// Decoding (grid sensitivity): centre = (2σ(tx,ty) − 0.5 + cell) × stride,
// size = (2σ(tw,th))² × anchor.
//
// Loss, per scale s over the positives P_s (YOLOv4's normalisers, mean-reduced as YOLOv5 does):
//   box  = mean_P (1 − CIoU(pred, target))                    weight box_weight (iou_normalizer 0.07)
//   obj  = mean_cells BCE(to, t) with t = max(CIoU, 0) (detached) on positives, 0 elsewhere,
//          times the scale's balance (4.0 at stride 8, 1.0 at stride 16: YOLOv5's P3/P4 weights)
//   cls  = mean_P mean_classes BCE(tc, one-hot)               weight cls_weight
// summed over the scales and multiplied by 3 / 2 (YOLOv4 sums three scales, this model has
// two, so the total keeps YOLOv4's magnitude), then by `loss_scale` (the trainer passes the
// nominal batch, 64: with gradients averaged over accumulated batches, each step's gradient is
// then YOLOv5's sum over a nominal batch, the scale its lr 0.01 is tuned for).
#include <array>
#include <cstdint>
#include <vector>

#include <torch/torch.h>

#include "liblearn/detect/myolov4.hpp"

namespace timclr::learn {

struct YoloLossConfig {
  double anchor_iou = 0.213;
  bool neighbour_cells = true;
  double box_weight = 0.07, obj_weight = 1.0, cls_weight = 0.5;
  std::array<double, kDetectionScales> balance{4.0, 1.0};
  double loss_scale = 1.0;
};

// The positives of one scale: index tensors (int64 [P]) and the matched boxes.
struct ScaleTargets {
  torch::Tensor batch, anchor, gy, gx;  // where each positive sits in the [B, 3, H, W] map
  torch::Tensor box;                    // [P, 4] target cx, cy, w, h in cells of this scale, relative to (gx, gy)
  torch::Tensor anchor_wh;              // [P, 2] the anchor's w, h in cells of this scale
  torch::Tensor cls;                    // [P] class index
};

// Targets for maps of the given spatial sizes ({H, W} per scale).
std::array<ScaleTargets, kDetectionScales> build_targets(
    const torch::Tensor& boxes, const std::vector<std::array<float, 2>>& anchors,
    const std::array<std::array<std::int64_t, 2>, kDetectionScales>& grids, const YoloLossConfig& config);

// CIoU of boxes given as cx, cy, w, h ([N, 4] each, same units); 1 − CIoU is the box loss.
torch::Tensor complete_iou(const torch::Tensor& a, const torch::Tensor& b);

struct YoloLoss {
  torch::Tensor total;          // scalar to back-propagate
  torch::Tensor box, obj, cls;  // its parts (before loss_scale), detached
  std::int64_t positives = 0;
};
YoloLoss yolo_loss(const DetectorOutput& out, const torch::Tensor& boxes,
                   const std::vector<std::array<float, 2>>& anchors, const YoloLossConfig& config);

// All predictions of a batch decoded: [B, N, 5 + classes] rows (cx, cy, w, h in input pixels,
// objectness probability, class probabilities), scale by scale, anchor, row, column order.
torch::Tensor decode(const DetectorOutput& out, const std::vector<std::array<float, 2>>& anchors);

}  // namespace timclr::learn
