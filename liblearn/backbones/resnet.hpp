#pragma once
// ResNet-18 cut at its blocks (He et al. 2016; torchvision's resnet18 layout):
//   C1 = conv1 7x7/2 + bn1 + ReLU + maxpool 3x3/2, C2..C5 = layer1..layer4 (two BasicBlocks each).
// A trunk holds a contiguous range of blocks [first, last] and names its tensors exactly as
// torchvision.models.resnet18().state_dict() does ("conv1.weight", "layer2.0.downsample.1.bias",
// ...), so a trunk registered under a prefix ("rgb.") loads and exports torchvision weights.
// `width` scales every channel count (64 * width, at least 1) for small CPU runs; width 1 is
// torchvision's network.
#include <cstdint>
#include <string>

#include <torch/torch.h>

#include "liblearn/backbones/batch_norm.hpp"

namespace timclr::learn {

enum class Block : int { c1 = 1, c2 = 2, c3 = 3, c4 = 4, c5 = 5 };

// Output channels of block `b` at `width` (C1: 64w, C2: 64w, C3: 128w, C4: 256w, C5: 512w).
std::int64_t block_channels(Block b, double width);
// "c3" -> Block::c3; DataError on other names.
Block parse_block(const std::string& name);
std::string block_name(Block b);

class BasicBlockImpl : public torch::nn::Module {
 public:
  BasicBlockImpl(std::int64_t in, std::int64_t out, std::int64_t stride);
  torch::Tensor forward(const torch::Tensor& x);
  // torchvision's zero_init_residual (moco-v3 builds its ResNets with it): the block's last BN
  // weight starts at 0, so each residual branch starts as the identity.
  void zero_init_residual();

 private:
  torch::nn::Conv2d conv1{nullptr}, conv2{nullptr};
  BatchNorm bn1{nullptr}, bn2{nullptr};
  torch::nn::Sequential downsample{nullptr};  // conv 1x1/stride + BN when the shape changes
};
TORCH_MODULE(BasicBlock);

class ResNetTrunkImpl : public torch::nn::Module {
 public:
  // Blocks first..last. `in_channels` is the input's channel count when first is C1 (3 RGB,
  // 1 depth), else the channels of the map fed in (block_channels(first - 1)).
  ResNetTrunkImpl(Block first, Block last, std::int64_t in_channels, double width);
  // Runs every block; returns the last block's map.
  torch::Tensor forward(torch::Tensor x);
  // Runs the blocks up to `stop` (default: all) and returns each block's output,
  // C(first)..C(min(last, stop)) in order; blocks after `stop` are not run.
  std::vector<torch::Tensor> forward_blocks(torch::Tensor x, Block stop = Block::c5);
  Block first() const { return first_; }
  Block last() const { return last_; }

 private:
  Block first_, last_;
  torch::nn::Conv2d conv1{nullptr};
  BatchNorm bn1{nullptr};
  torch::nn::Sequential layers[4] = {nullptr, nullptr, nullptr, nullptr};  // layer1..4, null outside [first, last]
};
TORCH_MODULE(ResNetTrunk);

// torchvision's initialisation: kaiming_normal_(fan_out, relu) for convs, BN weight 1 bias 0;
// with `zero_init_residual`, then every BasicBlock's bn2.weight 0 (torchvision's option).
void init_resnet_weights(torch::nn::Module& module, bool zero_init_residual = false);

}  // namespace timclr::learn
