#pragma once
// The settings `timclr pretrain` declares itself, beside those of the structs it composes (the
// views: augment::AugmentConfig; the loop: train/runner_settings.hpp; the learner's own options:
// its LearnerInfo). One struct: its members' initialisers are the defaults, its rows the flags,
// help and ranges; pretrain_options() is generated from the tables and config.json is their
// resolved values. The header has no libtorch.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "libdata/core/options.hpp"
#include "liblearn/train/runner_settings.hpp"

namespace timclr::learn {

struct PretrainSettings {
  std::string learner = "timclr";  // a row of learners()
  std::string shards;              // the pair-shard cache
  std::string out;                 // the run directory
  std::int64_t epochs = 100;
  std::int64_t max_steps = 0;
  std::int64_t batch = 32;         // pairs per step, over all ranks
  std::string pairs = "combined";  // combined | augment-only | natural-only
  std::string optimizer = "auto";  // lars | adamw | sgd once resolved
  double lr = 0.0;                 // 0: the optimiser's rule (resolve_pretrain_config)
  double wd = 1e-6;
  double warmup_epochs = 10.0;
  double holdout = 0.1;              // fraction of videos held out for `pretrain eval`
  std::string init_rgb, init_depth;  // torchvision ResNet-18 state dicts for the trunks

  TrainSchedule schedule() const { return {epochs, max_steps, lr, warmup_epochs, wd}; }

  static const std::vector<Setting<PretrainSettings>>& settings();
  // The values of these rows in a resolved config; a row it lacks (a config.json written before
  // the row existed) keeps its default.
  static PretrainSettings of(const nlohmann::json& resolved);
};

}  // namespace timclr::learn
