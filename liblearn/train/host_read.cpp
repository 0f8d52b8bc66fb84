#include "liblearn/train/host_read.hpp"

#include <atomic>

namespace timclr::learn {

namespace {
std::atomic<std::uint64_t> reads{0};
}

std::vector<double> read_to_host(const torch::Tensor& values) {
  ++reads;
  const auto host = values.detach().to(torch::kCPU, torch::kDouble).contiguous().view({-1});
  return {host.data_ptr<double>(), host.data_ptr<double>() + host.numel()};
}

std::uint64_t host_reads() { return reads.load(); }

torch::Tensor stage_to_device(const torch::Tensor& host, const torch::Device& device) {
  if (!device.is_cuda()) return host.to(device);
  return host.pin_memory().to(device, /*non_blocking=*/true);
}

}  // namespace timclr::learn
