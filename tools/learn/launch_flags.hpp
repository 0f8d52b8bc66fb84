#pragma once
// The data-parallel flags `timclr pretrain` and `timclr finetune` share (--rank, --world-size,
// --master, --dist-timeout, --dist-backend), read with the launcher's environment into a
// dist::LaunchEnv. They are not job settings: config.json does not record them, so the same
// config reruns on any number of processes.
#include <string>

#include <nlohmann/json.hpp>

#include "liblearn/dist/launch_env.hpp"
#include "liblearn/train/runner.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

po::options_description launch_flags();
learn::dist::LaunchEnv read_launch(const po::variables_map& vm);
// The last line of a training command: steps, loss, rate, data wait, and the all-reduce cost in
// a data-parallel run (printed by rank 0 only; other ranks print nothing).
void print_run_summary(const std::string& command, const learn::RunSummary& s, const std::string& unit, int rank);
// The settings a training command starts from, before its flags: those of --config FILE, or
// with `--out RUN --resume` the run's own config.json (DataError when it has none), else {}.
nlohmann::json earlier_settings(int argc, char** argv);

}  // namespace timclr::cli
