#pragma once
// The settings `timclr finetune` declares itself, beside those of the structs it composes (the
// detector: DetectorConfig in detect/myolov4.hpp; the augmentation: batches::DetectionAugmentConfig;
// the loop: train/runner_settings.hpp). One struct: its members' initialisers are the defaults,
// its rows the flags, help and ranges; finetune_options() is generated from the four tables and
// config.json is their resolved values. No libtorch.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "libdata/core/options.hpp"
#include "liblearn/train/runner_settings.hpp"

namespace timclr::learn {

struct FinetuneSettings {
  std::string data;  // detection shards to train on
  std::string val;   // detection shards scored at the end (and every val_every steps)
  std::int64_t val_every = 0;
  std::string out;   // the run directory
  std::string init;  // one file for every branch
  std::string init_rgb, init_depth, init_fusion;
  std::int64_t epochs = 26;
  std::int64_t max_steps = 0;
  std::int64_t batch = 8;           // images per forward pass, over all ranks
  std::int64_t nominal_batch = 64;  // images per optimiser step (gradient accumulation)
  double lr = 0.01;
  double momentum = 0.937;
  double wd = 5e-4;
  double warmup_epochs = 3.0;
  double multi_scale = 0.0;
  double ema_decay = 0.9999;
  double ema_tau = 2000.0;
  bool freeze_bn = false;
  std::string freeze = "none";  // none | encoder | trunks (detector_run.hpp's frozen_children)
  double anchor_iou = 0.213;
  bool neighbour_cells = true;
  double box_weight = 0.07;
  double obj_weight = 1.0;
  double cls_weight = 0.5;

  // The file --init-<branch> names for `branch` (rgb, depth, fusion): its own flag, else --init.
  const std::string& init_of(const std::string& branch) const;
  // Batches per optimiser step: round(nominal_batch / batch), at least 1.
  std::int64_t accumulate() const;

  TrainSchedule schedule() const { return {epochs, max_steps, lr, warmup_epochs, wd}; }

  static const std::vector<Setting<FinetuneSettings>>& settings();
  // The values of these rows in a resolved config; a row it lacks (a config.json written before
  // the row existed) keeps its default.
  static FinetuneSettings of(const nlohmann::json& resolved);
};

}  // namespace timclr::learn
