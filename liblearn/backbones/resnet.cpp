#include "liblearn/backbones/resnet.hpp"

#include <algorithm>
#include <cmath>

#include "libdata/core/error.hpp"

namespace timclr::learn {

namespace nn = torch::nn;

std::int64_t block_channels(Block b, double width) {
  static const std::int64_t base[] = {64, 64, 128, 256, 512};
  return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::lround(base[static_cast<int>(b) - 1] * width)));
}

Block parse_block(const std::string& name) {
  if (name == "c1") return Block::c1;
  if (name == "c2") return Block::c2;
  if (name == "c3") return Block::c3;
  if (name == "c4") return Block::c4;
  if (name == "c5") return Block::c5;
  throw DataError("unknown block '" + name + "' (expected c1, c2, c3, c4 or c5)");
}

std::string block_name(Block b) { return "c" + std::to_string(static_cast<int>(b)); }

namespace {
nn::Conv2d conv(std::int64_t in, std::int64_t out, std::int64_t k, std::int64_t stride, std::int64_t pad) {
  return nn::Conv2d(nn::Conv2dOptions(in, out, k).stride(stride).padding(pad).bias(false));
}
}  // namespace

BasicBlockImpl::BasicBlockImpl(std::int64_t in, std::int64_t out, std::int64_t stride) {
  conv1 = register_module("conv1", conv(in, out, 3, stride, 1));
  bn1 = register_module("bn1", BatchNorm(out));
  conv2 = register_module("conv2", conv(out, out, 3, 1, 1));
  bn2 = register_module("bn2", BatchNorm(out));
  if (stride != 1 || in != out)
    downsample = register_module("downsample", nn::Sequential(conv(in, out, 1, stride, 0), BatchNorm(out)));
}

torch::Tensor BasicBlockImpl::forward(const torch::Tensor& x) {
  // In place where torchvision is (ReLU(inplace=True), out += identity): the BN outputs are fresh
  // tensors that their backward does not need, and at 224 px each saved copy is ~100 MB.
  auto y = bn1(conv1(x)).relu_();
  y = bn2(conv2(y));
  y += downsample ? downsample->forward(x) : x;
  return y.relu_();
}

void BasicBlockImpl::zero_init_residual() {
  torch::NoGradGuard no_grad;
  torch::nn::init::zeros_(bn2->weight);
}

ResNetTrunkImpl::ResNetTrunkImpl(Block first, Block last, std::int64_t in_channels, double width)
    : first_(first), last_(last) {
  if (static_cast<int>(first) > static_cast<int>(last)) throw DataError("trunk: first block after last block");
  if (!(width > 0)) throw DataError("trunk: width must be positive");
  std::int64_t channels = in_channels;
  if (first == Block::c1) {
    const auto c1 = block_channels(Block::c1, width);
    conv1 = register_module("conv1", conv(in_channels, c1, 7, 2, 3));
    bn1 = register_module("bn1", BatchNorm(c1));
    channels = c1;
  }
  for (int b = std::max(2, static_cast<int>(first)); b <= static_cast<int>(last); ++b) {
    const auto out = block_channels(static_cast<Block>(b), width);
    const std::int64_t stride = b == 2 ? 1 : 2;
    layers[b - 2] = nn::Sequential(BasicBlock(channels, out, stride), BasicBlock(out, out, 1));
    register_module("layer" + std::to_string(b - 1), layers[b - 2]);
    channels = out;
  }
  init_resnet_weights(*this);
}

std::vector<torch::Tensor> ResNetTrunkImpl::forward_blocks(torch::Tensor x, Block stop) {
  std::vector<torch::Tensor> out;
  if (conv1) {
    x = torch::max_pool2d(bn1(conv1(x)).relu_(), 3, 2, 1);
    out.push_back(x);
  }
  for (int b = 2; b <= static_cast<int>(stop); ++b) {
    auto& layer = layers[b - 2];
    if (!layer) continue;
    x = layer->forward(x);
    out.push_back(x);
  }
  return out;
}

torch::Tensor ResNetTrunkImpl::forward(torch::Tensor x) { return forward_blocks(std::move(x)).back(); }

void init_resnet_weights(torch::nn::Module& module, bool zero_init_residual) {
  torch::NoGradGuard no_grad;
  // Children only: a module under construction is not yet owned by a shared_ptr.
  for (auto& m : module.modules(/*include_self=*/false)) {
    if (auto* c = m->as<nn::Conv2d>()) {
      nn::init::kaiming_normal_(c->weight, 0.0, torch::kFanOut, torch::kReLU);
    } else if (auto* bn = m->as<BatchNorm>()) {
      if (bn->options.affine) {
        nn::init::ones_(bn->weight);
        nn::init::zeros_(bn->bias);
      }
    }
  }
  if (!zero_init_residual) return;
  for (auto& m : module.modules(/*include_self=*/false))
    if (auto* block = m->as<BasicBlock>()) block->zero_init_residual();
}

}  // namespace timclr::learn
