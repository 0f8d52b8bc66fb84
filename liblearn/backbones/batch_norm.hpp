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
  torch::Tensor weight, bias, running_mean, running_var, num_batches_tracked;

 private:
  // Affine off under SyncBatchNorm: the autograd function takes defined tensors only, so it gets
  // an identity scale and shift, made once per device and dtype (not registered: the state dict
  // holds no weight or bias, as torch's BatchNorm(affine=False)).
  torch::Tensor identity_weight_, identity_bias_;
};
TORCH_MODULE(BatchNorm);

}  // namespace timclr::learn
