#pragma once
// A process group of a data-parallel job, over PyTorch's c10d: rendezvous through a TCPStore
// hosted by rank 0, ProcessGroupGloo for CPU tensors, ProcessGroupNCCL for CUDA tensors when the
// linked libtorch has CUDA (compiled only then). This header hides c10d: libtorch 1.13's groups
// derive from c10d::ProcessGroup, 2.x's from c10d::Backend, and only group.cpp names them.
//
// Every collective must be called by every rank in the same order (c10d matches them by
// sequence). Each blocks for at most the launch timeout; a failed or timed-out collective throws
// PeerFailure naming the ranks that stopped (each rank bumps a heartbeat counter in the store
// twice a second, so a rank killed or stopped is the one whose counter no longer moves).
//
// One group can be made current for the process (ScopedGroup); the modules that must see the
// whole global batch (SyncBatchNorm, the gathered negatives of the contrastive losses) ask for it
// with current_group() and behave as single-process code when there is none.
#include <chrono>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "liblearn/dist/launch_env.hpp"

namespace timclr::learn::dist {

// A collective failed because a peer died, hung or left: the message names the rank(s).
class PeerFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// An all-reduce in flight (async); wait() blocks until it is done (PeerFailure on failure).
class Pending {
 public:
  virtual ~Pending() = default;
  virtual void wait() = 0;
};

class Group {
 public:
  virtual ~Group() = default;
  virtual int rank() const = 0;
  virtual int world_size() const = 0;
  virtual std::string backend() const = 0;
  // In-place sum over ranks of `tensor` (contiguous), started now.
  virtual std::unique_ptr<Pending> allreduce_sum_async(torch::Tensor& tensor, const std::string& what) = 0;
  void allreduce_sum(torch::Tensor& tensor, const std::string& what) { allreduce_sum_async(tensor, what)->wait(); }
  // Rank 0's values of `tensor` on every rank (in place).
  virtual void broadcast(torch::Tensor& tensor, const std::string& what) = 0;
  // Every rank's `tensor` (same shape on all), concatenated along dim 0 in rank order.
  virtual torch::Tensor all_gather(const torch::Tensor& tensor, const std::string& what) = 0;
  virtual void barrier(const std::string& what) = 0;
  // Bytes this process has sent through all-reduces so far (the tensors' sizes).
  virtual std::uint64_t allreduce_bytes() const = 0;
};

// Joins the job `env` describes (blocking until every rank arrived, at most env.timeout):
// Gloo, or NCCL when env.backend says nccl or is auto and `device` is CUDA. DataError when the
// rendezvous fails or times out (naming the master address and what was waited for), or when the
// backend is not compiled in.
std::shared_ptr<Group> join(const LaunchEnv& env, const torch::Device& device);

// The current group of this process, or nullptr (single process, or world size 1).
Group* current_group();

// The group BatchNorm synchronises over: the current one, unless its scope turned that off.
Group* batch_norm_group();

// Makes `group` current for its lifetime (nested scopes restore the previous one);
// `sync_batch_norm` false keeps BatchNorm per rank (the gathers still run).
class ScopedGroup {
 public:
  explicit ScopedGroup(Group* group, bool sync_batch_norm = true);
  ~ScopedGroup();
  ScopedGroup(const ScopedGroup&) = delete;
  ScopedGroup& operator=(const ScopedGroup&) = delete;

 private:
  Group* previous_;
  bool previous_sync_;
};

}  // namespace timclr::learn::dist
