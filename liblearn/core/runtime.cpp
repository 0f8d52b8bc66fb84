#include "liblearn/core/runtime.hpp"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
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

// Threads of this process in state R (running or runnable), this one included.
long own_runnable_threads() {
  long n = 0;
  std::error_code ec;
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task", ec)) {
    std::ifstream stat(task.path() / "stat");
    std::string line;
    if (!std::getline(stat, line)) continue;
    const auto close = line.rfind(')');  // the name in parentheses may hold spaces
    if (close != std::string::npos && close + 2 < line.size() && line[close + 2] == 'R') ++n;
  }
  return std::max(1L, n);
}

// The work other processes give the cores: the 1-minute load average, capped by what runs now
// (/proc/loadavg's runnable count, less this thread). The average alone lags: it stays high for a
// minute after a build ends. False where /proc/loadavg cannot be read.
// The runnable count is sampled four times, 3 ms apart, and the least taken: a kernel worker or a
// short process caught running once is not work that holds a core.
bool other_work(double& load) {
  double one = 0;
  long least = -1;
  for (int k = 0; k < 4; ++k) {
    if (k) std::this_thread::sleep_for(std::chrono::milliseconds(3));
    std::ifstream in("/proc/loadavg");
    double five = 0, fifteen = 0;
    long running = 0, total = 0;
    char slash = 0;
    if (!(in >> one >> five >> fifteen >> running >> slash >> total) || slash != '/') return false;
    running -= own_runnable_threads();
    least = least < 0 ? running : std::min(least, running);
  }
  load = std::min(one, static_cast<double>(std::max(0L, least)));
  return true;
}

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

std::string busy_cores_note(double load, int cores, int threads) {
  if (threads < 2 || !(load + threads > cores + 0.5)) return {};
  std::ostringstream s;
  s << std::fixed << std::setprecision(1) << "timclr: note: load average " << load << " on " << cores
    << " cores: other work holds them, so these " << threads
    << " threads share what is left and the job runs slower than on a quiet machine (--threads N sets how many; "
       "README, \"Threads on a busy machine\")\n";
  return s.str();
}

int set_threads(int n) {
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (n > 0)
    torch::set_num_threads(n);
  else if (!env_set("OMP_NUM_THREADS"))
    torch::set_num_threads(cores);
  const int threads = torch::get_num_threads();
  static bool said = false;
  double load = 0;
  if (!said && other_work(load)) {
    const auto note = busy_cores_note(load, cores, threads);
    if (!note.empty()) {
      std::cerr << note;
      said = true;
    }
  }
  return threads;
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
