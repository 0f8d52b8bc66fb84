#pragma once
// What the libtorch runtime offers on this machine: version, threads, devices; and the process's
// allocator policy for tensor work.
#include <string>

namespace timclr::learn {

struct RuntimeInfo {
  std::string torch_version;  // e.g. "1.13.0" (from TORCH_VERSION macros)
  int intra_op_threads = 0;
  bool cuda_available = false;
  int cuda_devices = 0;
  std::string allocator;  // what keep_freed_memory() did, for `learn info`
};

RuntimeInfo runtime_info();

// Sets libtorch's intra-op threads: n > 0 exactly; 0 = one per hardware thread
// (std::thread::hardware_concurrency), unless OMP_NUM_THREADS is set, which then decides.
// libtorch's own default follows OpenMP's, which is 1 on some VMs with 2 cores (this project's
// CI machine), so "0" would otherwise mean one thread. Returns the count in force.
// When more than one thread is in force and other work holds the cores (the 1-minute load
// average, capped by the processes runnable now, plus the threads exceeds the cores by more than
// half a core), writes one note to stderr per process: the job will run slower than on a quiet
// machine. (--threads 1 is no cure for the detector: libtorch's single-threaded convolutions take
// another, 5x slower path at batch 1; benchmarks/threads_under_load.sh.)
int set_threads(int n);

// That note, or empty: `load` the 1-minute load average, `cores` the hardware threads, `threads`
// the intra-op threads in force.
std::string busy_cores_note(double load, int cores, int threads);

// Keeps freed host memory in the process for reuse (glibc: M_MMAP_MAX 0, M_TRIM_THRESHOLD 1 GiB).
// By default glibc serves each large tensor (≥ 128 KiB, adaptively up to 32 MiB) from a fresh
// mmap and unmaps it on free, so every forward pass touches, and page-faults in, hundreds of MB
// of new pages: on a 2-core VM that was over half of a MYOLOv4 batch-1 inference (425k faults
// in 18 passes; benchmarks/detector_vs_python.sh). Peak RSS is the same; freed memory is not
// returned to the system until exit. Does nothing, and says so, when the user chose: the
// environment sets TIMCLR_MALLOC=system, MALLOC_MMAP_MAX_, MALLOC_TRIM_THRESHOLD_,
// MALLOC_MMAP_THRESHOLD_ or a glibc.malloc tunable, or the C library is not glibc. Call it once,
// at the start of main, before threads exist. Returns what it did, in words.
std::string keep_freed_memory();

}  // namespace timclr::learn
