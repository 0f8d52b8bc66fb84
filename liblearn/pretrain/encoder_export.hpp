#pragma once
// `timclr pretrain export`: the query encoder of a run as a plain state dict that Python's
// torch.load reads as a dict and stage two (MYOLOv4) initialises from.
//   rgb.*      θ_q^RGB: a torchvision resnet18 trunk (conv1 ... layer4), 3-channel conv1
//   depth.*    θ_q^D: the same with a 1-channel conv1
//   fusion.conv.weight, fusion.bn.*  and  rgbd.layerK.*   θ_q^RGBD (fusion conv and fused blocks)
//   __metadata__  {format "timclr-encoder", format_version 1, learner, width, fuse_at,
//                  representations, input normalisation, cache manifest digest, step}
// Every C1–C5 tensor is exported; MYOLOv4 uses C1–C4 and the fusion conv.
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
