#pragma once
// The one place the training loop reads device values on the host. Each call is one
// device-to-host synchronisation (a GPU stalls its pipeline there), so the loop gathers what a
// step logs (losses, terms, gradient norm, the non-finite flag) into one tensor and reads it once
// per step. host_reads() counts the calls; a test bounds them per step, and
// tests/learn/gpu_readiness_test.cpp also scans the hot-loop sources for any other read.
#include <cstdint>
#include <vector>

#include <torch/torch.h>

namespace timclr::learn {

// `values` (any shape, dtype and device) as doubles, flattened: one synchronisation.
std::vector<double> read_to_host(const torch::Tensor& values);
// How many times read_to_host ran in this process.
std::uint64_t host_reads();

// The other direction: a host tensor (e.g. torch::from_blob over a batch buffer) on `device`.
// CUDA: staged through pinned memory and copied non_blocking on the current stream (the
// caching host allocator keeps the staging block until the copy is done), so the host goes on
// to the next batch; CPU: the tensor itself, no copy.
torch::Tensor stage_to_device(const torch::Tensor& host, const torch::Device& device);

}  // namespace timclr::learn
