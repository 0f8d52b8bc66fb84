#pragma once
// Dynamic loss scaling for fp16 training, as PyTorch's torch.cuda.amp.GradScaler does it: the
// loss is multiplied by a scale S before backward so that small gradients survive float16;
// before the update the gradients are multiplied by 1/S and checked; a step whose gradients
// hold an inf or NaN is skipped and S shrinks by `backoff`; after `growth_interval` clean steps
// in a row S grows by `growth`, unless that would overflow float32.
//
// Everything stays on the device (no host read): S is a float32 [1] tensor, the clean-step
// counter an int32 [1] tensor, and `found_inf` a float32 [1] tensor that the runner reads with
// the step's losses, its one read per step. On CUDA the work is PyTorch's own fused kernels
// (at::_amp_foreach_non_finite_check_and_unscale_, at::_amp_update_scale_); libtorch 1.13 has no
// CPU kernels for them, so on a CPU the same arithmetic runs as plain tensor ops (tested against
// the rules above). Both are exact: S is a power of two, so unscaling changes no finite gradient
// beyond its float rounding of g·S·(1/S).
//
// The scale and counter are part of the checkpoint (state()), so a resumed run scales as the
// uninterrupted one did.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <torch/torch.h>

namespace timclr::learn {

struct LossScaleConfig {
  bool enabled = false;
  double init_scale = 65536.0;  // 2^16, GradScaler's default
  double growth = 2.0;
  double backoff = 0.5;
  std::int64_t growth_interval = 2000;
};

class LossScaler {
 public:
  LossScaler(LossScaleConfig config, const torch::Device& device);
  bool enabled() const { return config_.enabled; }
  // loss × S (the loss itself when disabled).
  torch::Tensor scale(const torch::Tensor& loss) const;
  // Multiplies every defined gradient by 1/S in place and returns found_inf: 1 when any of them
  // holds an inf or NaN, else 0 (zeros when disabled).
  torch::Tensor unscale(const std::vector<torch::Tensor>& grads) const;
  // The end of a step: S and the counter move by found_inf (a [1] tensor, after any all-reduce).
  void update(const torch::Tensor& found_inf);
  // S as a [1] float32 tensor on the device (for the step's one read).
  const torch::Tensor& current() const { return scale_; }
  // "amp/scale", "amp/growth_tracker" (empty when disabled); load_state takes them back and
  // leaves S at its initial value when `state` has none (DataError when only one is there).
  std::map<std::string, torch::Tensor> state() const;
  void load_state(const std::map<std::string, torch::Tensor>& state);
  const LossScaleConfig& config() const { return config_; }

 private:
  LossScaleConfig config_;
  torch::Device device_;
  torch::Tensor scale_, growth_tracker_;
};

}  // namespace timclr::learn
