#pragma once
// MoCo v3's MLP (moco/builder.py _build_mlp): `layers` Linear layers; every hidden one is
// Linear(bias=False) + BN + ReLU; the last is Linear(bias=False), followed by a BatchNorm
// without affine parameters when `last_bn` (the projector) and by nothing for the predictor.
// Tensor names: "<k>.weight" for Linear k, "<k+1>.*" for its BN, as in an nn.Sequential.
#include <cstdint>

#include <torch/torch.h>

namespace timclr::learn {

struct MlpConfig {
  int layers = 2;
  std::int64_t in = 512, hidden = 4096, out = 256;
  bool last_bn = true;
};

class MlpImpl : public torch::nn::Module {
 public:
  explicit MlpImpl(const MlpConfig& config);
  torch::Tensor forward(const torch::Tensor& x) { return net->forward(x); }

 private:
  torch::nn::Sequential net{nullptr};
};
TORCH_MODULE(Mlp);

}  // namespace timclr::learn
