#include "liblearn/dist/gradient_sync.hpp"

#include <chrono>
#include <cstring>
#include <map>

#include "libdata/core/error.hpp"
#include "libdata/core/random.hpp"

namespace timclr::learn::dist {

GradientSync::GradientSync(Group& group, std::vector<torch::Tensor> params, std::size_t bucket_bytes)
    : group_(group), params_(std::move(params)) {
  const auto n = params_.size();
  bucket_of_.resize(n);
  slot_of_.resize(n);
  seen_.assign(n, false);
  std::size_t bytes = 0;
  for (std::size_t k = n; k-- > 0;) {
    const auto& p = params_[k];
    const auto size = static_cast<std::size_t>(p.numel() * p.element_size());
    const bool fresh = buckets_.empty() || bytes + size > bucket_bytes ||
                       buckets_.back().flat.scalar_type() != p.scalar_type() ||
                       buckets_.back().flat.device() != p.device();
    if (fresh) {
      buckets_.emplace_back();
      buckets_.back().flat = torch::empty({0}, p.options());
      bytes = 0;
    }
    auto& b = buckets_.back();
    bucket_of_[k] = buckets_.size() - 1;
    slot_of_[k] = b.params.size();
    b.offsets.push_back(b.params.empty() ? 0 : b.offsets.back() + params_[b.params.back()].numel());
    b.params.push_back(k);
    bytes += size;
  }
  for (auto& b : buckets_) {
    std::int64_t total = 0;
    for (const auto k : b.params) total += params_[k].numel();
    b.flat = torch::zeros({total}, params_[b.params.front()].options().requires_grad(false));
  }
  for (std::size_t k = 0; k < n; ++k)
    hooks_.push_back(params_[k].register_hook([this, k](const torch::Tensor& grad) { on_grad(k, grad); }));
}

GradientSync::~GradientSync() {
  for (std::size_t k = 0; k < hooks_.size(); ++k) params_[k].remove_hook(hooks_[k]);
  for (auto& b : buckets_) {
    if (!b.pending) continue;
    try {
      b.pending->wait();
    } catch (const std::exception&) {  // already reported by the failure that unwinds us
    }
  }
}

void GradientSync::arm() {
  std::lock_guard<std::mutex> lock(mutex_);
  armed_ = true;
  next_launch_ = 0;
  std::fill(seen_.begin(), seen_.end(), false);
  for (auto& b : buckets_) b.ready = 0;
}

void GradientSync::on_grad(std::size_t k, const torch::Tensor& grad) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!armed_ || seen_[k]) return;
  seen_[k] = true;
  auto& b = buckets_[bucket_of_[k]];
  auto slice = b.flat.narrow(0, b.offsets[slot_of_[k]], params_[k].numel());
  torch::NoGradGuard no_grad;
  const auto& earlier = params_[k].grad();  // accumulated by the step's earlier micro-batches
  if (earlier.defined())
    torch::add_out(slice, earlier.reshape({-1}), grad.reshape({-1}));
  else
    slice.copy_(grad.reshape({-1}));
  ++b.ready;
  launch_ready();
}

void GradientSync::launch_ready() {
  while (next_launch_ < buckets_.size() && buckets_[next_launch_].ready == buckets_[next_launch_].params.size()) {
    auto& b = buckets_[next_launch_];
    b.pending = group_.allreduce_sum_async(b.flat, "gradient all-reduce (bucket " + std::to_string(next_launch_) +
                                                       " of " + std::to_string(buckets_.size()) + ")");
    ++next_launch_;
  }
}

double GradientSync::finish() {
  std::unique_lock<std::mutex> lock(mutex_);
  torch::NoGradGuard no_grad;
  // Parameters the backward pass did not reach: their gradient so far (or zeros).
  for (std::size_t i = next_launch_; i < buckets_.size(); ++i) {
    auto& b = buckets_[i];
    for (std::size_t s = 0; s < b.params.size(); ++s) {
      const auto k = b.params[s];
      if (seen_[k]) continue;
      auto slice = b.flat.narrow(0, b.offsets[s], params_[k].numel());
      const auto& g = params_[k].grad();
      if (g.defined())
        slice.copy_(g.reshape({-1}));
      else
        slice.zero_();
      ++b.ready;
    }
  }
  launch_ready();
  armed_ = false;
  lock.unlock();
  const auto t0 = std::chrono::steady_clock::now();
  for (auto& b : buckets_) {
    b.pending->wait();
    b.pending.reset();
  }
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double inv = 1.0 / group_.world_size();
  for (auto& b : buckets_) {
    b.flat.mul_(inv);
    for (std::size_t s = 0; s < b.params.size(); ++s) {
      const auto k = b.params[s];
      auto& p = params_[k];
      // A parameter no rank's loss reached keeps no gradient, as in a single process.
      if (!seen_[k] && !p.grad().defined()) continue;
      const auto avg = b.flat.narrow(0, b.offsets[s], p.numel()).view(p.sizes());
      if (p.grad().defined())
        p.mutable_grad().copy_(avg);
      else
        p.mutable_grad() = avg.clone();
    }
  }
  return waited;
}

namespace {

void broadcast_tensors(Group& group, const std::vector<torch::Tensor>& all) {
  torch::NoGradGuard no_grad;
  std::map<std::pair<int, std::string>, std::vector<torch::Tensor>> by_type;
  for (const auto& t : all) by_type[{static_cast<int>(t.scalar_type()), t.device().str()}].push_back(t);
  for (auto& [type, tensors] : by_type) {
    std::vector<torch::Tensor> flat_parts;
    for (const auto& t : tensors) flat_parts.push_back(t.reshape({-1}));
    auto flat = torch::cat(flat_parts);
    group.broadcast(flat, "broadcast of rank 0's weights");
    std::int64_t at = 0;
    for (auto& t : tensors) {
      t.copy_(flat.narrow(0, at, t.numel()).view(t.sizes()));
      at += t.numel();
    }
  }
}

}  // namespace

void broadcast_module(Group& group, torch::nn::Module& module) {
  auto all = module.parameters(true);
  for (const auto& b : module.buffers(true)) all.push_back(b);
  broadcast_tensors(group, all);
}

void broadcast_buffers(Group& group, torch::nn::Module& module) { broadcast_tensors(group, module.buffers(true)); }

void check_replicas(Group& group, torch::nn::Module& module, const std::string& when) {
  torch::NoGradGuard no_grad;
  // A 64-bit checksum over every tensor's bytes in a fixed order: SplitMix64's mixer chained
  // over 8-byte words (the tail zero-padded), so any flipped bit changes it (header-only, so the
  // model-only build needs no hashing library). A tensor is copied only when it is not already
  // contiguous on the CPU (one tensor at a time).
  std::uint64_t h = kGoldenGamma;
  const auto add = [&](const torch::Tensor& t) {
    const auto c = t.detach().to(torch::kCPU).contiguous();
    const auto* bytes = static_cast<const unsigned char*>(c.data_ptr());
    const std::size_t n = c.numel() * c.element_size();
    std::size_t i = 0;
    for (; i + 8 <= n; i += 8) {
      std::uint64_t w = 0;
      std::memcpy(&w, bytes + i, 8);
      h = mix64(h ^ w);
    }
    std::uint64_t tail = 0;
    std::memcpy(&tail, bytes + i, n - i);
    h = mix64(h ^ tail ^ (static_cast<std::uint64_t>(n) << 32));
  };
  const auto parameters = module.parameters(true);
  for (const auto& p : parameters) add(p);
  for (const auto& b : module.buffers(true)) add(b);
  const std::int64_t sum = static_cast<std::int64_t>(h);
  // The checksum travels on the weights' device (a NCCL group all-gathers CUDA tensors only).
  const auto device = parameters.empty() ? torch::Device(torch::kCPU) : parameters.front().device();
  const auto mine = torch::full({1}, sum, torch::TensorOptions().dtype(torch::kLong).device(device));
  const auto all = group.all_gather(mine, "all-gather of the weight checksums").cpu();
  std::string differ;
  for (int r = 1; r < group.world_size(); ++r)
    if (all[r].item<std::int64_t>() != all[0].item<std::int64_t>()) differ += " " + std::to_string(r);
  if (!differ.empty())
    throw DataError("distributed: the weights of rank(s)" + differ + " differ from rank 0's " + when +
                    " (a bug: data-parallel replicas must stay identical)");
}

}  // namespace timclr::learn::dist
