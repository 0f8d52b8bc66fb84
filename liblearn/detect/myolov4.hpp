#pragma once
// MYOLOv4 (docs/method.md, stage 2): a multimodal YOLOv4 whose feature extractor (MFEF) is the
// TimCLR encoder's RGB and depth ResNet-18 trunks, fused by concat + 1x1 conv, up to C4:
//
//   rgb  C1..C3 ┐ fusion (concat + 1x1 conv + BN + ReLU) ─ rgbd.layer3 (C4) ─ SPP ─┐
//   depth C1..C3┘          └──────────────── C3 ──────────── PAN (top-down, bottom-up) ─ heads
//
// The fusion point is a switch (fuse_at c3 | c4 | c5, as the encoder's): at c4 the trunks run
// separately to C4 and fuse there, and their C3 maps are joined for PAN by a new concat + 1x1
// conv ("join3"); at c5 (the encoder fused after C5, which the detector does not use) both C3
// and C4 are joined by new convs ("join3", "join4"). modality rgb or depth keeps one trunk.
//
// Outputs: two scales, stride 8 (from C3) and 16 (from C4), 3 anchors each; a scale's raw map
// is [B, 3, H, W, 5 + classes] = (tx, ty, tw, th, objectness, class logits...). Decoding
// (yolo_loss.hpp) uses YOLOv4's grid sensitivity: centre (2σ(t) − 0.5 + cell) × stride, size
// (2σ(t))² × anchor.
//
// Tensor names (documented for users moving the weights; names before the neck are exactly
// the encoder export's, i.e. torchvision's under a prefix):
//   rgb.{conv1,bn1,layer1,layer2[,layer3]}.*  depth.* (the same; conv1 has 3 input channels with
//   depth encoding colorjet)  fusion.{conv,bn}.*  rgbd.layer3.* (fused C4 at fuse_at c3)
//   join3.*, join4.* (new joins, see above)  neck.*  head.p3.*, head.p4.*
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "libdata/core/options.hpp"
#include "liblearn/backbones/colorjet.hpp"
#include "liblearn/backbones/resnet.hpp"
#include "liblearn/backbones/rgbd_encoder.hpp"

namespace timclr::learn {

inline constexpr int kAnchorsPerScale = 3;
inline constexpr int kDetectionScales = 2;
inline constexpr std::array<int, kDetectionScales> kDetectionStrides{8, 16};

struct DetectorConfig {
  std::string modality = "rgbd";            // rgb | depth | rgbd
  std::string depth_encoding = "raw";       // raw (1 channel) | colorjet (3-channel ColorJet image)
  double width = 1.0;                       // channel multiplier of trunks and neck
  Block fuse_at = EncoderConfig{}.fuse_at;  // the encoder's: a pretrained export fits by default
  std::int64_t classes = 1;
  // 6 anchors (w, h in input pixels), the 3 of stride 8 first, each scale's by area.
  std::vector<std::array<float, 2>> anchors;
  // Side the prior biases are initialised for (objectness bias log(8 / cells)).
  std::int64_t prior_size = 416;

  // --modality, --depth-encoding, --width, --fuse-at: declared here once (the class count
  // comes from the data, the anchors from --anchors or the training boxes).
  static const std::vector<Setting<DetectorConfig>>& settings();
};

// DataError on a bad modality, encoding, class count or anchor count.
void validate(const DetectorConfig& config);

// The model's options as `timclr finetune` declares them (modality, depth-encoding, fuse-at,
// width, anchors): declared here, beside the model, once; finetune_options() adds the run's.
const std::vector<OptionDecl>& detector_options();

struct DetectorOutput {
  std::array<torch::Tensor, kDetectionScales> maps;  // [B, 3, H, W, 5 + classes] raw logits
};

class MYoloV4Impl : public torch::nn::Module {
 public:
  explicit MYoloV4Impl(DetectorConfig config);
  // rgb [B,3,S,S] (normalised as the input spec says), depth [B,1,S,S] in [0,1] (0 = no reading);
  // S a multiple of 16. A modality's unused input may be undefined.
  DetectorOutput forward(const torch::Tensor& rgb, const torch::Tensor& depth);
  const DetectorConfig& config() const { return config_; }
  // Memory layout of the weights, and of the inputs forward() is given (it converts them):
  // ChannelsLast (NHWC) lets oneDNN's CPU convolutions skip their layout reorders, 1.6x faster
  // at 416 px (benchmarks/detector_vs_python.sh); inference loads use it on CPU. Outputs are
  // the same maps (contiguous) either way, to float rounding.
  void set_memory_format(at::MemoryFormat format);
  // Whether channels-last is faster for inputs of `batch` x `side` px: libtorch sends a conv to
  // oneDNN only when the batch is above 1, its kernel above 3x3, or its input above 20480 values,
  // and its fallback is several times slower on channels-last tensors (135 ms against 79 NCHW
  // at 128 px batch 1, width 1). True when every conv of the network goes to oneDNN.
  bool channels_last_pays(std::int64_t batch, std::int64_t side) const;
  at::MemoryFormat memory_format() const { return memory_format_; }
  // The feature extractor's modules (trunks, fusion, joins), e.g. to freeze their BN.
  std::vector<std::shared_ptr<torch::nn::Module>> mfef_modules() const;

 private:
  torch::Tensor encode_depth(const torch::Tensor& depth) const;

  DetectorConfig config_;
  at::MemoryFormat memory_format_ = at::MemoryFormat::Contiguous;
  ResNetTrunk rgb_trunk{nullptr}, depth_trunk{nullptr}, fused_trunk{nullptr};
  FusionUnit fusion{nullptr}, join3{nullptr}, join4{nullptr};  // backbones/fusion.hpp
  torch::nn::Sequential spp_pre{nullptr}, spp_post{nullptr}, td_reduce{nullptr}, lateral3{nullptr}, td_block{nullptr},
      bu_down{nullptr}, bu_block{nullptr};
  std::array<torch::nn::Sequential, kDetectionScales> heads{nullptr, nullptr};
};
TORCH_MODULE(MYoloV4);

}  // namespace timclr::learn
