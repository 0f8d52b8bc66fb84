#include "tools/learn/launch_flags.hpp"

#include <iostream>

namespace timclr::cli {

po::options_description launch_flags() {
  po::options_description d("data-parallel training (torchrun / Slurm variables are read too; see README)");
  d.add_options()("rank", po::value<int>(), "this process's rank (overrides RANK / SLURM_PROCID)")(
      "world-size", po::value<int>(), "number of processes (overrides WORLD_SIZE / SLURM_NTASKS)")(
      "local-rank", po::value<int>(),
      "this process's rank on its node: its GPU with --device cuda (overrides LOCAL_RANK / SLURM_LOCALID)")(
      "master", po::value<std::string>(), "HOST:PORT of rank 0's store (overrides MASTER_ADDR / MASTER_PORT)")(
      "dist-timeout", po::value<double>()->default_value(300),
      "seconds to wait for the other ranks at start and in each collective before failing")(
      "dist-backend", po::value<std::string>()->default_value("auto"), "auto (nccl on cuda, else gloo), gloo or nccl");
  return d;
}

learn::dist::LaunchEnv read_launch(const po::variables_map& vm) {
  learn::dist::LaunchFlags f;
  if (vm.count("rank")) f.rank = vm["rank"].as<int>();
  if (vm.count("world-size")) f.world_size = vm["world-size"].as<int>();
  if (vm.count("local-rank")) f.local_rank = vm["local-rank"].as<int>();
  if (vm.count("master")) f.master = vm["master"].as<std::string>();
  f.timeout_s = vm["dist-timeout"].as<double>();
  f.backend = vm["dist-backend"].as<std::string>();
  return learn::dist::read_launch_env(f);
}

void print_run_summary(const std::string& command, const learn::RunSummary& s, const std::string& unit, int rank) {
  if (rank != 0) return;
  std::cout << command << ": " << s.steps << " steps, last loss " << s.last_loss << ", " << s.samples_per_second << " "
            << unit << "/s, data wait " << 100.0 * s.data_wait_fraction << " % of step time";
  if (s.world_size > 1)
    std::cout << "; " << s.world_size << " ranks, all-reduce wait " << 1000.0 * s.comm_wait_per_step << " ms/step, "
              << s.comm_bytes_per_step / 1e6 << " MB all-reduced/step/rank";
  std::cout << "\n";
}

}  // namespace timclr::cli
