#pragma once
// A small pair cache for the learner tests, built once per machine (keyed by its parameters)
// through the real CLI: synthetic NTU (clean, 12 videos of 80 frames at 320x180), catalog,
// registration, pair build (Δt 20, 4 pairs per video, 64-pixel height). Read-only: copy first.
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

namespace timclr::test {

std::filesystem::path learn_pair_cache();

// Detection shards for the detector tests, built once per machine through the real CLI:
// `synth people` (48 images, 320x180, non-square so the letterbox pads), import, relabel to one
// person class, a 75/25 train/test split by image, and `labels shards` of each split at 128 px.
// Returns the folder holding split.json, train/ and test/. Read-only: copy first.
std::filesystem::path learn_detection_fixture();

// `pretrain` arguments of a tiny TimCLR on learn_pair_cache(): width 1/8, 32-pixel views,
// batch 8, 4 epochs, one thread (bit-exact). `overrides` replace or add flags ("--size" ->
// "96"); a flag mapped to "" is dropped, one mapped to "-" is a bare switch.
std::string tiny_pretrain(const std::filesystem::path& out, const std::map<std::string, std::string>& overrides = {});

// The "model" tensors of a checkpoint.pt, by name; checkpoint_tensors(file, "optim"): the
// optimiser's, by "<slot>/<name>".
std::map<std::string, torch::Tensor> checkpoint_tensors(const std::filesystem::path& file, const std::string& part);
std::map<std::string, torch::Tensor> checkpoint_model(const std::filesystem::path& file);

// The records of RUN_DIR/metrics.jsonl, in order.
std::vector<nlohmann::json> read_metrics(const std::filesystem::path& run);

// /usr/bin/python3 with torch and torchvision, or "" when they are missing.
std::string torch_python();

// Path of tests/learn/reference.py in the source tree.
std::string reference_script();
// A TCP port on 127.0.0.1 that nothing listened on a moment ago (for a rendezvous).
int free_port();

}  // namespace timclr::test
