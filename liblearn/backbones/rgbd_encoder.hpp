#pragma once
// The RGB-D encoder of TimCLR (docs/method.md, stage 1): an RGB ResNet-18 and a depth ResNet-18, whose
// maps at the fusion point are concatenated and reduced by a 1x1 conv + BN + ReLU back to that
// block's width, then the remaining blocks of a fused trunk and global average pooling.
//
// Tensor names (all torchvision's under a prefix, so Python reads them):
//   rgb.*     a full torchvision resnet18 trunk (conv1, bn1, layer1..layer4), 3-channel input
//   depth.*   the same with a 1-channel conv1
//   fusion.conv.weight, fusion.bn.*   the 1x1 reduction (in: 2 x C(fuse_at), out: C(fuse_at))
//   rgbd.layerK.*   the fused trunk: blocks after the fusion point (layer3, layer4 at c3)
// forward() returns three pooled representations: the fused one and each unimodal one (the
// unimodal trunks run to C5 on their own; the fused trunk starts from their maps at fuse_at).
#include <cstdint>

#include <torch/torch.h>

#include "liblearn/backbones/resnet.hpp"

namespace timclr::learn {

struct EncoderConfig {
  double width = 1.0;         // channel multiplier (1 = ResNet-18)
  Block fuse_at = Block::c3;  // c3 (the paper's best), c4 or c5
};

struct Representations {
  torch::Tensor rgbd, rgb, depth;  // [B, C5 channels] each; a tensor is undefined when not computed
};

// Which representations a caller needs; unneeded trunks are not run.
struct Needs {
  bool rgbd = true, rgb = true, depth = true;
};

class RgbdEncoderImpl : public torch::nn::Module {
 public:
  explicit RgbdEncoderImpl(EncoderConfig config);
  // rgb [B,3,S,S] (ImageNet-normalised), depth [B,1,S,S] (scaled to [0,1]).
  Representations forward(const torch::Tensor& rgb, const torch::Tensor& depth, Needs needs = {});
  std::int64_t feature_dim() const { return block_channels(Block::c5, config_.width); }
  const EncoderConfig& config() const { return config_; }
  // The unimodal trunks (C1–C5), e.g. to read their block outputs.
  ResNetTrunk rgb_trunk_module() const { return rgb_trunk; }
  ResNetTrunk depth_trunk_module() const { return depth_trunk; }

 private:
  EncoderConfig config_;
  ResNetTrunk rgb_trunk{nullptr}, depth_trunk{nullptr}, fused_trunk{nullptr};
  torch::nn::Conv2d fusion_conv{nullptr};
  BatchNorm fusion_bn{nullptr};
};
TORCH_MODULE(RgbdEncoder);

}  // namespace timclr::learn
