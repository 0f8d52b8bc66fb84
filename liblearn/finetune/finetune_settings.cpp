#include "liblearn/finetune/finetune_settings.hpp"

#include <algorithm>
#include <cmath>

namespace timclr::learn {

const std::vector<Setting<FinetuneSettings>>& FinetuneSettings::settings() {
  using S = FinetuneSettings;
  static const std::vector<Setting<S>> rows = {
      setting("data", &S::data, "detection shards to train on (a `timclr labels shards` output, e.g. the train split)"),
      setting("val", &S::val,
              "detection shards scored with COCO AP at the end of the run (val-metrics.json, val.jsonl)"),
      setting("val-every", &S::val_every, "with --val: also score every N optimiser steps (0 = only at the end)",
              at_least(0)),
      setting("out", &S::out, "run directory (config, checkpoints, metrics, loss curve)"),
      setting("init", &S::init, "one file for every branch: a `timclr pretrain export` (or a finetune RUN_DIR)"),
      setting("init-rgb", &S::init_rgb, "RGB branch: an export, a torchvision ResNet-18 file or a finetune RUN_DIR"),
      setting("init-depth", &S::init_depth,
              "depth branch: an export, a torchvision ResNet-18 file or a finetune RUN_DIR"),
      setting("init-fusion", &S::init_fusion, "fusion conv and fused C4: an export or a finetune RUN_DIR"),
      setting("epochs", &S::epochs, "passes over the training images", at_least(1)),
      setting("max-steps", &S::max_steps, "stop after this many optimiser steps (0 = all epochs)", at_least(0)),
      setting("batch", &S::batch,
              "images per forward pass, over all ranks (each of N data-parallel ranks takes batch / N)", at_least(1)),
      setting("nominal-batch", &S::nominal_batch, "images per optimiser step, reached by gradient accumulation",
              at_least(1)),
      setting("lr", &S::lr, "SGD learning rate (for the nominal batch)", above(0)),
      setting("momentum", &S::momentum, "SGD momentum (Nesterov)", between(0, 1, false, true)),
      setting("wd", &S::wd, "weight decay on weights only (never on biases and BN parameters)", at_least(0)),
      setting("warmup-epochs", &S::warmup_epochs,
              "linear warm-up before the cosine decay (capped within a shorter run)", at_least(0)),
      setting("multi-scale", &S::multi_scale,
              "per batch, resize to a side drawn in size x [1 - f, 1 + f] (multiples of 16)",
              between(0, 1, false, true)),
      setting("ema-decay", &S::ema_decay, "EMA of the weights: decay at the end of the ramp", between(0, 1)),
      setting("ema-tau", &S::ema_tau, "EMA ramp: decay x (1 - exp(-updates / tau))", above(0)),
      setting("freeze-bn", &S::freeze_bn, "keep the feature extractor's BatchNorm statistics and affine frozen"),
      added_later(
          setting("freeze", &S::freeze,
                  "none (train everything); encoder (keep fixed what a pretraining export gives: the RGB and depth "
                  "trunks, the fusion conv and the fused C4; train the joins, neck and heads: a frozen probe); trunks "
                  "(keep only the RGB and depth trunks fixed). Frozen parts run with BN in eval mode and have no "
                  "optimiser state",
                  one_of({"none", "encoder", "trunks"})),
          "none"),
      setting("anchor-iou", &S::anchor_iou, "a box also takes every anchor above this IoU (YOLOv4's iou_thresh)",
              between(0, 1)),
      setting("neighbour-cells", &S::neighbour_cells, "a box also goes to the two nearer neighbour cells (YOLOv5)"),
      setting("box-weight", &S::box_weight, "weight of 1 - CIoU (YOLOv4's iou_normalizer)", at_least(0)),
      setting("obj-weight", &S::obj_weight, "weight of the objectness BCE", at_least(0)),
      setting("cls-weight", &S::cls_weight, "weight of the class BCE", at_least(0)),
  };
  return rows;
}

FinetuneSettings FinetuneSettings::of(const nlohmann::json& resolved) {
  FinetuneSettings s;
  apply_settings(s, settings(), resolved);
  return s;
}

const std::string& FinetuneSettings::init_of(const std::string& branch) const {
  const std::string& own = branch == "rgb" ? init_rgb : branch == "depth" ? init_depth : init_fusion;
  return own.empty() ? init : own;
}

std::int64_t FinetuneSettings::accumulate() const {
  return std::max<std::int64_t>(1, std::llround(static_cast<double>(nominal_batch) / static_cast<double>(batch)));
}

}  // namespace timclr::learn
