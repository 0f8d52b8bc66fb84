#pragma once
// Data-parallel gradients without c10d's internal Reducer (libtorch's C++ API has no
// DistributedDataParallel): the trained parameters are cut into buckets of about `bucket_bytes`
// in reverse registration order (roughly the order backward produces their gradients). A hook on
// each parameter copies its gradient into its bucket's flat buffer as soon as autograd computes
// it; a full bucket starts an asynchronous all-reduce at once, so communication overlaps the rest
// of the backward pass. Buckets start strictly in index order on every rank (c10d matches
// collectives by sequence). finish() starts the buckets still open (parameters this backward did
// not reach contribute their current gradient, or zeros), waits for all, and sets every
// gradient to the average over ranks.
//
// Gradient accumulation: only the backward pass that completes an optimiser step is armed; its
// hooks add the gradient accumulated so far, so one all-reduce per step carries the sum.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include <torch/torch.h>

#include "liblearn/dist/group.hpp"

namespace timclr::learn::dist {

class GradientSync {
 public:
  GradientSync(Group& group, std::vector<torch::Tensor> params, std::size_t bucket_bytes = 25u << 20);
  ~GradientSync();
  GradientSync(const GradientSync&) = delete;
  GradientSync& operator=(const GradientSync&) = delete;

  // The next backward pass completes a step: its hooks feed the buckets.
  void arm();
  // After that backward pass: every gradient averaged over ranks. Returns the seconds spent
  // waiting for the all-reduces here (the part the backward pass did not hide).
  double finish();
  std::size_t buckets() const { return buckets_.size(); }

 private:
  struct Bucket {
    torch::Tensor flat;
    std::vector<std::size_t> params;    // indices into params_
    std::vector<std::int64_t> offsets;  // of each in flat
    std::size_t ready = 0;
    std::unique_ptr<Pending> pending;
  };
  void on_grad(std::size_t param, const torch::Tensor& grad);
  void launch_ready();  // mutex held

  Group& group_;
  std::vector<torch::Tensor> params_;
  std::vector<std::size_t> bucket_of_;  // per parameter
  std::vector<std::size_t> slot_of_;    // position within its bucket
  std::vector<bool> seen_;
  std::vector<unsigned> hooks_;
  std::vector<Bucket> buckets_;
  std::size_t next_launch_ = 0;
  bool armed_ = false;
  std::mutex mutex_;
};

// Rank 0's values of every parameter and buffer of `module`, on every rank (one broadcast per
// dtype, over a flat copy).
void broadcast_module(Group& group, torch::nn::Module& module);
// The same for the buffers alone (BatchNorm's running statistics when each rank normalises its
// own batch: DDP's broadcast_buffers, so that the replicas stay identical).
void broadcast_buffers(Group& group, torch::nn::Module& module);
// The same for the buffers alone (BatchNorm's running statistics when each rank normalises its
// own batch: DDP's broadcast_buffers, so that the replicas stay identical).
void broadcast_buffers(Group& group, torch::nn::Module& module);

// Checks that every rank holds bit-identical parameters and buffers: a digest of their bytes
// (XXH3, streamed tensor by tensor), all-gathered. Divergence without a PeerFailure is a bug,
// reported as DataError naming the ranks and `when`.
void check_replicas(Group& group, torch::nn::Module& module, const std::string& when);

}  // namespace timclr::learn::dist
