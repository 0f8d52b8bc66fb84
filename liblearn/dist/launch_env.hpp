#pragma once
// Where this process sits in a distributed job, read the way cluster launchers say it:
//   torchrun / scripts/launch-local: RANK, WORLD_SIZE, LOCAL_RANK, MASTER_ADDR, MASTER_PORT;
//   Slurm (srun):                     SLURM_PROCID, SLURM_NTASKS, SLURM_LOCALID, and the master
//                                     from MASTER_ADDR or else the first host of SLURM_JOB_NODELIST
//                                     (port MASTER_PORT or 29500);
//   flags:                            --rank R --world-size N --master HOST:PORT (override both).
// torchrun's variables win over Slurm's when both are set (torchrun inside an sbatch job).
// No variables and no flags = a single process (world size 1): nothing distributed happens.
#include <chrono>
#include <functional>
#include <optional>
#include <string>

namespace timclr::learn::dist {

struct LaunchEnv {
  int rank = 0;
  int world_size = 1;
  int local_rank = 0;  // this process's rank on its node (LOCAL_RANK, SLURM_LOCALID, --local-rank)
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  std::string source = "single process";                         // "torchrun variables", "Slurm variables" or "flags"
  std::chrono::milliseconds timeout{std::chrono::seconds(300)};  // rendezvous and every collective
  std::string backend = "auto";                                  // auto (nccl on cuda, else gloo), gloo or nccl
  bool distributed() const { return world_size > 1; }
};

// Flags that override the environment (unset = not given).
struct LaunchFlags {
  std::optional<int> rank, world_size, local_rank;
  std::string master;  // HOST:PORT or ""
  double timeout_s = 300;
  std::string backend = "auto";
};

using Getenv = std::function<std::optional<std::string>(const std::string&)>;
// The process environment.
std::optional<std::string> process_env(const std::string& name);

// The launch description from `env` and `flags`. DataError naming the variable or flag for a
// value that is not a number, a rank outside [0, world size), a master without a port, a
// Slurm job without a node list or MASTER_ADDR, or a non-positive timeout.
LaunchEnv read_launch_env(const LaunchFlags& flags, const Getenv& env = process_env);

// The device a rank trains on: "cpu", or for "cuda" the GPU of its node-local rank,
// cuda:LOCAL_RANK, among `cuda_devices` visible ones. One visible device is every rank's (a
// launcher that gives each task its own GPU through CUDA_VISIBLE_DEVICES, e.g. Slurm's
// --gpus-per-task=1). DataError for cuda with no device, or a local rank with no GPU of its own
// (which NCCL would refuse later as "Duplicate GPU detected"). A pure function of its
// arguments, so tests inject any device count.
struct RankDevice {
  bool cuda = false;
  int index = -1;  // the CUDA device index; -1 for cpu
};
RankDevice rank_device(const std::string& device, int local_rank, int cuda_devices);

// The first host of a Slurm node list: "gpu[03-05,09],cpu1" -> "gpu03", "n1,n2" -> "n1".
std::string first_slurm_host(const std::string& nodelist);

}  // namespace timclr::learn::dist
