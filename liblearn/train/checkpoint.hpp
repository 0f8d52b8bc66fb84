#pragma once
// One training checkpoint = one file: every parameter and buffer of the model ("model/<name>"),
// the optimiser's state ("optim/<slot>/<name>") and a JSON string "meta" (step, epoch, batch,
// whatever the runner needs to continue exactly). Written through a temporary file, fsync and
// rename, so a kill -9 at any point leaves the previous checkpoint or the new one, never half.
#include <filesystem>
#include <map>
#include <string>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

namespace timclr::learn {

void save_checkpoint(const std::filesystem::path& file, const torch::nn::Module& model,
                     const std::map<std::string, torch::Tensor>& optimizer_state, const nlohmann::json& meta);

struct LoadedCheckpoint {
  nlohmann::json meta;
  std::map<std::string, torch::Tensor> optimizer_state;
};

// Restores every parameter and buffer of `model` in place (DataError naming the file and the
// tensor when one is missing or has another shape) and returns the rest.
LoadedCheckpoint load_checkpoint(const std::filesystem::path& file, torch::nn::Module& model);

}  // namespace timclr::learn
