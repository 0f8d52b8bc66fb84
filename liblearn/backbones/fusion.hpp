#pragma once
// The fusion unit of TimCLR's RGB-D encoder (the paper's Sec. III-A-3) and of MYOLOv4, one
// module for both: an RGB and a depth map of c channels each, concatenated (RGB first), a 1x1
// conv without bias back to c channels, BatchNorm, ReLU. Tensor names (under the owner's
// prefix, e.g. "fusion."): conv.weight, bn.{weight,bias,running_mean,running_var,
// num_batches_tracked} — so an encoder export's fusion loads into the detector's as it is.
// fold_batch_norms folds its BN into the conv (they are registered in that order).
#include <cstdint>

#include <torch/torch.h>

#include "liblearn/backbones/batch_norm.hpp"

namespace timclr::learn {

class FusionUnitImpl : public torch::nn::Module {
 public:
  explicit FusionUnitImpl(std::int64_t channels);
  torch::Tensor forward(const torch::Tensor& rgb, const torch::Tensor& depth);

  torch::nn::Conv2d conv{nullptr};
  BatchNorm bn{nullptr};
};
TORCH_MODULE(FusionUnit);

}  // namespace timclr::learn
