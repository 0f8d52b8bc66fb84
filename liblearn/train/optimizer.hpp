#pragma once
// Optimisers written here so that their whole state is a set of named tensors (checkpointed and
// restored exactly, on any libtorch version) and LARS exists at all (libtorch has none).
//   sgd    PyTorch's SGD: buf ← μ buf + (g + λ p); p ← p − lr buf (nesterov: g + λp + μ buf)
//   adamw  Loshchilov & Hutter: p ← p (1 − lr λ); Adam moments with bias correction
//   lars   MoCo v3's LARS (moco/optimizer.py): for tensors with more than one dimension
//          d = g + λ p scaled by the trust ratio η ‖p‖ / ‖d‖ (η = 0.001), 1-D tensors (biases,
//          BN) get neither decay nor adaptation; buf ← μ buf + d; p ← p − lr buf
// Weight decay never touches 1-D tensors (biases and BN parameters), for every optimiser.
#include <map>
#include <string>
#include <vector>

#include <torch/torch.h>

namespace timclr::learn {

struct OptimizerConfig {
  std::string kind = "lars";  // sgd | adamw | lars
  double weight_decay = 1e-6;
  double momentum = 0.9;                          // sgd, lars
  bool nesterov = false;                          // sgd
  double beta1 = 0.9, beta2 = 0.999, eps = 1e-8;  // adamw
  double trust = 0.001;                           // lars η
};

class Optimizer {
 public:
  // `params`: name → tensor (only those with requires_grad are stepped). DataError on an unknown kind.
  Optimizer(std::vector<std::pair<std::string, torch::Tensor>> params, OptimizerConfig config);
  // One update of every parameter that has a gradient, at learning rate `lr`.
  void step(double lr);
  void zero_grad();
  // The whole state ("<slot>/<param name>" → tensor, "step" → int64 scalar), for checkpoints.
  std::map<std::string, torch::Tensor> state() const;
  // Restores state() output; DataError when a slot is missing or has another shape.
  void load_state(const std::map<std::string, torch::Tensor>& state);
  const OptimizerConfig& config() const { return config_; }

 private:
  torch::Tensor& slot(const std::string& name, std::size_t i);
  OptimizerConfig config_;
  std::vector<std::pair<std::string, torch::Tensor>> params_;
  std::map<std::string, std::vector<torch::Tensor>> slots_;  // slot name → per-parameter buffer
  std::int64_t steps_ = 0;
};

// Linear warm-up from 0 over `warmup` steps, then a half-cosine from `base` to 0 at `total`.
double warmup_cosine_lr(double base, std::int64_t step, std::int64_t warmup, std::int64_t total);

// The warm-up of a run of `total` steps: warmup_epochs x steps_per_epoch when that is shorter
// than the run; otherwise (a --max-steps cut) the schedule's own warm-up fraction of the run,
// warmup_epochs / epochs x total, and `notice` says so. DataError when even that fills the run
// (--warmup-epochs >= --epochs), naming the flags to fix.
std::int64_t warmup_steps(double warmup_epochs, std::int64_t steps_per_epoch, std::int64_t epochs, std::int64_t total,
                          std::string& notice);

}  // namespace timclr::learn
