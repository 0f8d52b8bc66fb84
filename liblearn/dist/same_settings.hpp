#pragma once
// Every rank of a data-parallel job must run with the same settings: different --width or
// --modality give tensors of different shapes, which c10d's collectives do not survive (Gloo
// aborts the process), and a different --seed, --lr or --batch silently trains something no
// config.json records. check_same_settings compares the ranks' resolved settings right after
// the rendezvous, before any weight moves.
#include <set>
#include <string>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "liblearn/dist/group.hpp"

namespace timclr::learn::dist {

// Gathers every rank's `settings` (minus the top-level keys in `ignored`, which may differ:
// thread counts, paths written by rank 0 alone) and, where any differs from rank 0's, throws
// DataError on every rank naming the first setting that differs (one level into object-valued
// keys such as "learner-options") with each rank's value: "distributed: the ranks were started
// with different settings: --width is 0.125 on rank 0 but 0.25 on rank 1 (...)". Two small
// all-gathers on `device` (CUDA tensors for NCCL).
void check_same_settings(Group& group, const nlohmann::json& settings, const std::set<std::string>& ignored,
                         const torch::Device& device);

}  // namespace timclr::learn::dist
