#include "liblearn/backbones/mlp.hpp"

#include "libdata/core/error.hpp"
#include "liblearn/backbones/batch_norm.hpp"

namespace timclr::learn {

namespace nn = torch::nn;

MlpImpl::MlpImpl(const MlpConfig& config) {
  if (config.layers < 1) throw DataError("an MLP needs at least one layer");
  net = nn::Sequential();
  std::int64_t in = config.in;
  for (int l = 0; l < config.layers; ++l) {
    const bool last = l + 1 == config.layers;
    const std::int64_t out = last ? config.out : config.hidden;
    net->push_back(nn::Linear(nn::LinearOptions(in, out).bias(false)));
    if (!last) {
      net->push_back(BatchNorm(out));
      net->push_back(nn::ReLU());
    } else if (config.last_bn) {
      net->push_back(BatchNorm(BatchNormOptions(out).with_affine(false)));
    }
    in = out;
  }
  register_module("net", net);
}

}  // namespace timclr::learn
