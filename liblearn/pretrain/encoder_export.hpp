#pragma once
// `timclr pretrain export`: the query encoder of a run as a plain state dict that Python's
// torch.load reads as a dict and stage two (MYOLOv4) initialises from.
//   rgb.*      θ_q^RGB: torchvision resnet18 blocks C1..C(unimodal_at) (conv1 ... layer2 at the
//              paper's c3; ... layer4 for the unimodal baselines), 3-channel conv1
//   depth.*    θ_q^D: the same with a 1-channel conv1
//   fusion.conv.weight, fusion.bn.*  and  rgbd.layerK.*   θ_q^RGBD (fusion conv and fused blocks)
//   __metadata__  {format "timclr-encoder", format_version 2, learner, width, fuse-at,
//                  unimodal-at, depth-encoding, representations, input normalisation, cache
//                  manifest digest}; the settings under their flags' names, as in config.json
//                  (format_version 1 wrote fuse_at, unimodal_at, depth_encoding; still read)
// Every tensor of the encoder is exported; MYOLOv4 loads every rgb.* and depth.* tensor at the
// paper's layout (c3), the fusion conv and rgbd.layer3 (C4), and skips rgbd.layer4.
#include <filesystem>

#include <nlohmann/json.hpp>

namespace timclr::learn {

struct ExportSummary {
  std::size_t tensors = 0;
  nlohmann::json metadata;
};

// DataError when `run_dir` is not a finished or checkpointed pretraining run.
ExportSummary export_encoder(const std::filesystem::path& run_dir, const std::filesystem::path& out);

}  // namespace timclr::learn
