#pragma once
// The RGB-D encoder of TimCLR (docs/method.md, stage 1; the paper's Sec. III-A-3): RGB and depth
// backbones of ResNet-18 blocks C1..C(fuse_at), whose maps are concatenated and reduced by a 1x1
// conv + BN + ReLU back to that block's width, then the remaining blocks of a fused trunk and
// global average pooling. The unimodal representations q^RGB and q^D are the backbones' own
// pooled outputs at the fusion point (C3 at c3), so the crossmodal losses train exactly the
// C1..C3 weights MYOLOv4 inherits.
//
// Tensor names (all torchvision's under a prefix, so Python reads them):
//   rgb.*     torchvision resnet18 blocks C1..C(unimodal_at): conv1, bn1, layer1, layer2 at c3
//   depth.*   the same with a 1-channel conv1 (3 channels with depth-encoding colorjet)
//   fusion.conv.weight, fusion.bn.*   the 1x1 reduction (in: 2 x C(fuse_at), out: C(fuse_at))
//   rgbd.layerK.*   the fused trunk: blocks after the fusion point (layer3, layer4 at c3)
//
// unimodal_at = c5 keeps whole ResNet-18 backbones (conv1 .. layer4) that pool at C5: the
// unimodal baselines of the paper's Table III, and TimCLR's `--unimodal-at c5` ablation (the
// layout before the paper-faithful one; a deviation, named in the README).
#include <cstdint>
#include <string>

#include <torch/torch.h>

#include "libdata/core/options.hpp"
#include "liblearn/backbones/fusion.hpp"
#include "liblearn/backbones/resnet.hpp"

namespace timclr::learn {

struct EncoderConfig {
  double width = 1.0;         // channel multiplier (1 = ResNet-18)
  Block fuse_at = Block::c3;  // c3 (the paper's best), c4 or c5
  // Last block of the RGB and depth backbones, where q^RGB and q^D pool: fuse_at (the paper)
  // or c5 (whole ResNet-18s). DataError when before fuse_at.
  Block unimodal_at = Block::c3;
  // moco-v3 builds its ResNets with torchvision's zero_init_residual=True.
  bool zero_init_residual = true;
  // raw: the depth trunk takes depth as one channel (the paper); colorjet: as a 3-channel
  // ColorJet image (backbones/colorjet.hpp), the input CJ-MYOLOv4's depth trunk takes, so that a
  // depth trunk pretrained on it initialises that detector as trained (not from RGB weights).
  std::string depth_encoding = "raw";

  // --width, --fuse-at, --zero-init-residual, --depth-encoding: declared here once for every
  // contrastive learner
  // (unimodal_at is the learner's to set: learners/learner.hpp).
  static const std::vector<Setting<EncoderConfig>>& settings();
};

// The fusion points a user may choose, by name: c3 (the paper's), c4, c5.
const std::vector<std::pair<std::string, Block>>& fusion_points();

// --fuse-at bound to `member` of any struct that builds an RGB-D trunk (the encoder here, the
// detector in detect/myolov4.hpp): one flag, one help, one range, one parse.
template <class Config>
Setting<Config> fuse_at_setting(Block Config::*member) {
  return named_setting("fuse-at", member, fusion_points(),
                       "fusion point of the RGB and depth backbones: c3 (the paper's), c4 or c5");
}

struct Representations {
  torch::Tensor rgbd, rgb, depth;  // [B, representation_dim(name)] each; undefined when not computed
};

// Which representations a caller needs; unneeded trunks (and blocks) are not run.
struct Needs {
  bool rgbd = true, rgb = true, depth = true;
};

class RgbdEncoderImpl : public torch::nn::Module {
 public:
  explicit RgbdEncoderImpl(EncoderConfig config);
  // rgb [B,3,S,S] (ImageNet-normalised), depth [B,1,S,S] (scaled to [0,1]; colour-mapped here
  // with depth-encoding colorjet).
  Representations forward(const torch::Tensor& rgb, const torch::Tensor& depth, Needs needs = {});
  // Width of a representation: C5's channels for "rgbd", C(unimodal_at)'s for "rgb" and "depth".
  std::int64_t representation_dim(const std::string& name) const;
  const EncoderConfig& config() const { return config_; }
  // The unimodal backbones (C1..C(unimodal_at)), e.g. to read their block outputs.
  ResNetTrunk rgb_trunk_module() const { return rgb_trunk; }
  ResNetTrunk depth_trunk_module() const { return depth_trunk; }

 private:
  EncoderConfig config_;
  ResNetTrunk rgb_trunk{nullptr}, depth_trunk{nullptr}, fused_trunk{nullptr};
  FusionUnit fusion{nullptr};
};
TORCH_MODULE(RgbdEncoder);

}  // namespace timclr::learn
