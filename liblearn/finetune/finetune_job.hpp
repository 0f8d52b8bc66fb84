#pragma once
// `timclr finetune`: MYOLOv4 trained on detection shards into a run directory
// (detector_run.hpp), with the pretraining runner (train/runner.hpp): the same checkpoints,
// exact resume, config.json, metrics.jsonl, loss.png and progress line.
//
// Defaults and what they mean (finetune_options() has each):
// - SGD, Nesterov momentum 0.937, lr 0.01 for a nominal batch of 64 images reached by gradient
//   accumulation (accumulate = round(64 / batch)); the loss is scaled by the nominal batch so
//   a step's gradient is YOLOv5's sum over 64 images (yolo_loss.hpp); weight decay 5e-4 on
//   weights only; 3 warm-up epochs then cosine decay.
// - Input: RGB (v / 255 - ImageNet mean) / std, as the TimCLR encoder saw it; depth
//   min(mm / 10000, 1), 0 = no reading, the encoder's scale.
// - An EMA of the weights (decay 0.9999 ramped by 1 − exp(−updates / 2000)) is kept in the
//   checkpoint and is what evaluation, detection and export use.
#include <nlohmann/json.hpp>

#include "liblearn/dist/launch_env.hpp"
#include "liblearn/train/runner.hpp"

namespace timclr::learn {

class InitSources;  // detector_run.hpp

struct FinetuneRequest {
  nlohmann::json settings;  // finetune_options() names
  bool resume = false;
  bool quiet = false;
  dist::LaunchEnv launch;  // this process's place in a data-parallel run (one process by default)
};

// The full config: defaults, the anchors (k-means on the training boxes when not given), the
// categories, the input spec, the shards' manifest digest. DataError on bad values or shards.
nlohmann::json resolve_finetune_config(const nlohmann::json& settings);
// The same, reading --init through `sources` (which keeps what it read for the job's branches).
nlohmann::json resolve_finetune_config(const nlohmann::json& settings, InitSources& sources);

// Runs (or resumes) the job; with --val, scores the EMA model on it at the end.
RunSummary run_finetune(const FinetuneRequest& request);

}  // namespace timclr::learn
