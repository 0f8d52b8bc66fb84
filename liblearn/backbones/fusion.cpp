#include "liblearn/backbones/fusion.hpp"

namespace timclr::learn {

FusionUnitImpl::FusionUnitImpl(std::int64_t channels) {
  conv = register_module("conv", torch::nn::Conv2d(torch::nn::Conv2dOptions(2 * channels, channels, 1).bias(false)));
  bn = register_module("bn", BatchNorm(channels));
}

torch::Tensor FusionUnitImpl::forward(const torch::Tensor& rgb, const torch::Tensor& depth) {
  return bn(conv(torch::cat({rgb, depth}, 1))).relu_();
}

}  // namespace timclr::learn
