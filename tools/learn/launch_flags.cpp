#include "tools/learn/launch_flags.hpp"

#include <cstdio>
#include <iostream>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/progress.hpp"

namespace timclr::cli {

nlohmann::json earlier_settings(int argc, char** argv) {
  po::options_description first("first pass");
  first.add_options()("config", po::value<std::string>())("out", po::value<std::string>())("resume", po::bool_switch());
  po::variables_map vm;
  po::store(po::command_line_parser(argc, argv).options(first).allow_unregistered().run(), vm);
  if (vm.count("config")) return read_json(vm["config"].as<std::string>());
  if (!vm["resume"].as<bool>() || !vm.count("out")) return nlohmann::json::object();
  // `--out RUN --resume`: the run's own settings.
  const auto saved = std::filesystem::path(vm["out"].as<std::string>()) / "config.json";
  if (!std::filesystem::exists(saved))
    throw DataError(vm["out"].as<std::string>() +
                    ": nothing to resume (no config.json, which a run directory holds from its start): check "
                    "--out, or start the run without --resume");
  return read_json(saved);
}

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
  char line[512];
  if (s.steps_run == 0) {
    std::snprintf(line, sizeof line, "%s: finished before, at step %lld of %lld (last loss %.4g); nothing run now\n",
                  command.c_str(), static_cast<long long>(s.steps), static_cast<long long>(s.total_steps), s.last_loss);
    std::cout << line;
    return;
  }
  std::snprintf(line, sizeof line,
                "%s: step %lld of %lld, %lld run in %s (%.3g steps/s, %.1f %s/s), last loss %.4g, "
                "data wait %.1f %% of step time",
                command.c_str(), static_cast<long long>(s.steps), static_cast<long long>(s.total_steps),
                static_cast<long long>(s.steps_run), clock_text(s.seconds).c_str(),
                s.seconds > 0 ? static_cast<double>(s.steps_run) / s.seconds : 0.0, s.samples_per_second, unit.c_str(),
                s.last_loss, 100.0 * s.data_wait_fraction);
  std::cout << line;
  if (s.skipped_steps > 0) {
    std::snprintf(line, sizeof line, "; %lld steps skipped by loss scaling (gradients not finite)",
                  static_cast<long long>(s.skipped_steps));
    std::cout << line;
  }
  if (s.world_size > 1) {
    std::snprintf(line, sizeof line, "; %d ranks, all-reduce wait %.1f ms/step, %.1f MB all-reduced/step/rank",
                  s.world_size, 1000.0 * s.comm_wait_per_step, s.comm_bytes_per_step / 1e6);
    std::cout << line;
  }
  std::cout << "\n";
}

}  // namespace timclr::cli
