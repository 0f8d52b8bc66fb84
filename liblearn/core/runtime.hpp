#pragma once
// What the libtorch runtime offers on this machine: version, threads, devices.
#include <string>

namespace timclr::learn {

struct RuntimeInfo {
  std::string torch_version;  // e.g. "1.13.0" (from TORCH_VERSION macros)
  int intra_op_threads = 0;
  bool cuda_available = false;
  int cuda_devices = 0;
};

RuntimeInfo runtime_info();

}  // namespace timclr::learn
