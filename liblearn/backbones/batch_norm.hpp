#pragma once
// BatchNorm over [N, C] or [N, C, H, W], the one normalisation layer of every model here. Its
// tensors are torch's (weight, bias, running_mean, running_var, num_batches_tracked), so state
// dicts keep torchvision's names. In training mode it normalises with the statistics of the
// global batch: with a current distributed group (dist/group.hpp) they are all-reduced across
// ranks (SyncBatchNorm, dist/collectives.hpp); alone it is exactly torch::batch_norm. In eval
// mode it uses the running statistics.
#include <cstdint>

#include <torch/torch.h>

namespace timclr::learn {

struct BatchNormOptions {
  BatchNormOptions(std::int64_t features) : features(features) {}  // NOLINT: implicit, as torch's
  std::int64_t features;
  bool affine = true;
  double eps = 1e-5;
  double momentum = 0.1;
  BatchNormOptions& with_affine(bool a) {
    affine = a;
    return *this;
  }
};

class BatchNormImpl : public torch::nn::Module {
 public:
  explicit BatchNormImpl(BatchNormOptions options);
  torch::Tensor forward(const torch::Tensor& x);
  void reset_running_stats();

  BatchNormOptions options;
  // Set by fold_batch_norms: the layer's affine map lives in the conv before it, and forward is
  // the identity (eval mode only; a folded model is for inference, never trained or exported).
  bool folded = false;
  torch::Tensor weight, bias, running_mean, running_var, num_batches_tracked;

 private:
  // Affine off under SyncBatchNorm: the autograd function takes defined tensors only, so it gets
  // an identity scale and shift, made once per device and dtype (not registered: the state dict
  // holds no weight or bias, as torch's BatchNorm(affine=False)).
  torch::Tensor identity_weight_, identity_bias_;
};
TORCH_MODULE(BatchNorm);

// Folds every BatchNorm into the Conv2d registered just before it in the same parent module (the
// layout of every model here: conv1/bn1, "0" conv / "1" BN of a Sequential, conv/bn of a join):
// w' = w γ / sqrt(σ² + ε), b' = (b − μ) γ / sqrt(σ² + ε) + β, with the running statistics, in
// float64 then cast back. The BN then passes its input through. For eval mode only: call it on a
// model loaded for inference, once it is on its device (libtorch cannot re-register a conv's
// bias, so a bias-free conv gets its new bias as a plain member that a later to() leaves behind). Returns how many were
// folded; a BatchNorm whose preceding sibling is not a Conv2d of as many output channels is left as it is.
int fold_batch_norms(torch::nn::Module& model);

}  // namespace timclr::learn
