#pragma once
// The settings of the training loop every job declares (seed, threads, checkpoints, device,
// precision, ...): one struct, its members' initialisers the defaults, its rows the flags, help
// and ranges (libdata/core/options.hpp). No libtorch: the study's contract and the flag parser
// read the same rows. A job may give a row another default (finetune checkpoints every 50 steps)
// with merge_options; the resolved value reaches the struct through apply_settings.
#include <cstdint>
#include <string>
#include <vector>

#include "libdata/core/options.hpp"

namespace timclr::learn {

// --log-every's default.
inline constexpr double kDefaultLogEvery = 30.0;

// The schedule rows every job declares with defaults of its own (epochs, max-steps, lr,
// warmup-epochs, wd): the job hands them to runner_config from its settings struct.
struct TrainSchedule {
  std::int64_t epochs = 1;
  std::int64_t max_steps = 0;  // 0 = all epochs
  double lr = 0.1;
  double warmup_epochs = 0;
  double wd = 0;
};

struct RunnerSettings {
  std::uint64_t seed = 0;
  int threads = 0;       // libtorch threads, 0 = one per core
  int data_threads = 1;  // augmentation threads
  std::int64_t checkpoint_every = 100;
  double log_every = kDefaultLogEvery;
  bool keep_checkpoints = false;
  std::string device = "cpu";
  bool verify = true;
  bool deterministic = false;
  bool sync_bn = true;
  std::string precision = "auto";   // fp32 | bf16 | fp16 once resolved (resolve_precision)
  std::string loss_scale = "auto";  // dynamic | off once resolved
  std::int64_t loss_scale_growth_interval = 2000;
  std::string channels_last = "auto";  // auto | true | false

  static const std::vector<Setting<RunnerSettings>>& settings();
  // The values of these rows in a resolved config; a row it lacks (a config.json written before
  // the row existed) keeps its default.
  static RunnerSettings of(const nlohmann::json& resolved);
};

}  // namespace timclr::learn
