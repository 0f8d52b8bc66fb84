#include "liblearn/backbones/rgbd_encoder.hpp"

#include "libdata/core/error.hpp"
#include "liblearn/backbones/colorjet.hpp"

namespace timclr::learn {

const std::vector<std::pair<std::string, Block>>& fusion_points() {
  static const std::vector<std::pair<std::string, Block>> points = {
      {"c3", Block::c3}, {"c4", Block::c4}, {"c5", Block::c5}};
  return points;
}

const std::vector<Setting<EncoderConfig>>& EncoderConfig::settings() {
  static const std::vector<Setting<EncoderConfig>> rows = {
      setting("width", &EncoderConfig::width,
              "ResNet-18 channel multiplier (1 = torchvision's network; 0.125 for quick CPU runs)",
              between(0, 8, true)),
      fuse_at_setting(&EncoderConfig::fuse_at),
      setting("zero-init-residual", &EncoderConfig::zero_init_residual,
              "each residual block's last BN weight starts at 0 (moco-v3's ResNets; false: 1)"),
      added_later(
          setting("depth-encoding", &EncoderConfig::depth_encoding,
                  "raw (depth as 1 channel, the paper) or colorjet (as a ColorJet image: a depth trunk for CJ-MYOLOv4)",
                  one_of(depth_encodings())),
          "raw"),
  };
  return rows;
}

namespace nn = torch::nn;

RgbdEncoderImpl::RgbdEncoderImpl(EncoderConfig config) : config_(config) {
  if (static_cast<int>(config.unimodal_at) < static_cast<int>(config.fuse_at))
    throw DataError("the unimodal backbones must reach the fusion point (unimodal-at " +
                    block_name(config.unimodal_at) + " is before fuse-at " + block_name(config.fuse_at) + ")");
  rgb_trunk = register_module("rgb", ResNetTrunk(Block::c1, config.unimodal_at, 3, config.width));
  depth_trunk = register_module(
      "depth", ResNetTrunk(Block::c1, config.unimodal_at, depth_channels(config.depth_encoding), config.width));
  const auto c = block_channels(config.fuse_at, config.width);
  fusion = register_module("fusion", FusionUnit(c));
  if (config.fuse_at != Block::c5) {
    const auto next = static_cast<Block>(static_cast<int>(config.fuse_at) + 1);
    fused_trunk = register_module("rgbd", ResNetTrunk(next, Block::c5, c, config.width));
  }
  init_resnet_weights(*this, config.zero_init_residual);
}

std::int64_t RgbdEncoderImpl::representation_dim(const std::string& name) const {
  return block_channels(name == "rgbd" ? Block::c5 : config_.unimodal_at, config_.width);
}

Representations RgbdEncoderImpl::forward(const torch::Tensor& rgb, const torch::Tensor& depth, Needs needs) {
  Representations out;
  const auto pool = [](const torch::Tensor& x) { return x.mean({2, 3}); };
  const int fuse = static_cast<int>(config_.fuse_at);
  torch::Tensor rgb_at_fuse, depth_at_fuse;
  // A backbone runs to its last block when its own representation is needed, else only to the
  // fusion point.
  if (needs.rgb || needs.rgbd) {
    const auto maps = rgb_trunk->forward_blocks(rgb, needs.rgb ? config_.unimodal_at : config_.fuse_at);
    rgb_at_fuse = maps[fuse - 1];
    if (needs.rgb) out.rgb = pool(maps.back());
  }
  if (needs.depth || needs.rgbd) {
    const auto maps = depth_trunk->forward_blocks(encode_depth(depth, config_.depth_encoding),
                                                  needs.depth ? config_.unimodal_at : config_.fuse_at);
    depth_at_fuse = maps[fuse - 1];
    if (needs.depth) out.depth = pool(maps.back());
  }
  if (needs.rgbd) {
    auto x = fusion->forward(rgb_at_fuse, depth_at_fuse);  // concat + 1x1 conv + BN + ReLU
    if (fused_trunk) x = fused_trunk->forward(x);
    out.rgbd = pool(x);
  }
  return out;
}

}  // namespace timclr::learn
