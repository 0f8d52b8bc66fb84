#include "liblearn/core/runtime.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <thread>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <torch/torch.h>
#include <torch/version.h>

namespace timclr::learn {

namespace {

std::string& allocator_policy() {
  static std::string policy = "system default (keep_freed_memory not called)";
  return policy;
}

bool env_set(const char* name) { return std::getenv(name) != nullptr; }

}  // namespace

std::string keep_freed_memory() {
  auto& policy = allocator_policy();
#if defined(__GLIBC__)
  const char* choice = std::getenv("TIMCLR_MALLOC");
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if (choice && !std::strcmp(choice, "system")) {
    policy = "system default (TIMCLR_MALLOC=system)";
  } else if (env_set("MALLOC_MMAP_MAX_") || env_set("MALLOC_TRIM_THRESHOLD_") || env_set("MALLOC_MMAP_THRESHOLD_") ||
             (tunables && std::strstr(tunables, "glibc.malloc."))) {
    policy = "as the environment sets it (MALLOC_* or GLIBC_TUNABLES)";
  } else if (mallopt(M_MMAP_MAX, 0) == 1 && mallopt(M_TRIM_THRESHOLD, 1 << 30) == 1) {
    // 1 GiB: mallopt takes an int; with no mmap, the heap shrinks only past a 1 GiB free top.
    policy = "freed memory kept for reuse (glibc M_MMAP_MAX 0, M_TRIM_THRESHOLD 1 GiB; TIMCLR_MALLOC=system undoes)";
  } else {
    policy = "system default (mallopt refused)";
  }
#else
  policy = "system default (not glibc)";
#endif
  return policy;
}

int set_threads(int n) {
  if (n > 0)
    torch::set_num_threads(n);
  else if (!env_set("OMP_NUM_THREADS"))
    torch::set_num_threads(static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  return torch::get_num_threads();
}

RuntimeInfo runtime_info() {
  RuntimeInfo info;
  info.torch_version = TORCH_VERSION;
  info.intra_op_threads = at::get_num_threads();
  info.cuda_available = torch::cuda::is_available();
  info.cuda_devices = info.cuda_available ? static_cast<int>(torch::cuda::device_count()) : 0;
  info.allocator = allocator_policy();
  return info;
}

}  // namespace timclr::learn
