#pragma once
// One training checkpoint = one file: every parameter and buffer of the model ("model/<name>"),
// the optimiser's state ("optim/<slot>/<name>") and a JSON string "meta" (step, epoch, batch,
// whatever the runner needs to continue exactly). Written through a temporary file, fsync and
// rename, so a kill -9 at any point leaves the previous checkpoint or the new one, never half.
#include <filesystem>
#include <map>
#include <string>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "liblearn/train/loss_scaler.hpp"
#include "liblearn/train/optimizer.hpp"
#include "liblearn/train/runner.hpp"

namespace timclr::learn {

void save_checkpoint(const std::filesystem::path& file, const torch::nn::Module& model,
                     const std::map<std::string, torch::Tensor>& optimizer_state, const nlohmann::json& meta);

struct LoadedCheckpoint {
  nlohmann::json meta;
  std::map<std::string, torch::Tensor> optimizer_state;
};

// Restores every parameter and buffer of `model` in place (DataError naming the file and the
// tensor when one is missing or has another shape) and returns the rest.
LoadedCheckpoint load_checkpoint(const std::filesystem::path& file, torch::nn::Module& model);

// A run's checkpoint (RUN_DIR/checkpoint.pt) as the runner writes and reads it: the model, the
// optimiser's state and the loss scale, with the run's shape and settings in its meta. Only the
// writing rank (`lead`) saves; every rank restores.
class RunCheckpoint {
 public:
  RunCheckpoint(const RunnerConfig& config, torch::nn::Module& model, Optimizer& optimizer, LossScaler& scaler,
                std::int64_t total_steps, std::int64_t steps_per_epoch, bool lead);
  // Writes the checkpoint of step `at` (atomic), with the hooks' states (hooks.hpp; null: none)
  // in its meta, and with keep_checkpoints a copy as checkpoints/step-NNNNNNN.pt.
  void save(std::int64_t at, const nlohmann::json& hook_states = nullptr) const;
  // Restores the model, optimiser and loss scale and returns the checkpoint's step, with the
  // hooks' states in `hook_states` when given (null when the checkpoint carries none). DataError
  // naming the file when it records no step or one outside this run, another number of steps
  // per epoch, or other settings than the run's (a hand-edited config.json).
  std::int64_t restore(nlohmann::json* hook_states = nullptr) const;

 private:
  const RunnerConfig& config_;
  torch::nn::Module& model_;
  Optimizer& optimizer_;
  LossScaler& scaler_;
  std::int64_t total_, steps_per_epoch_;
  bool lead_;
};

}  // namespace timclr::learn
