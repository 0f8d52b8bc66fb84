#pragma once
// What `timclr pretrain` and `timclr finetune` share about a job's settings: declared options
// resolved against the user's values, the device, and the --resume rule (a run continues only
// with the settings it was made with, except those that cannot change its numbers).
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "libdata/core/directory_lock.hpp"
#include "libdata/core/options.hpp"
#include "liblearn/dist/group.hpp"
#include "liblearn/train/runner.hpp"

namespace timclr::learn {

// The runner's settings both jobs declare (RunnerSettings' rows: seed, threads, data-threads,
// checkpoint-every, keep-checkpoints, device, verify, sync-bn, precision, ...); a job merges them
// after its own rows and may override a default (merge_options).
const std::vector<OptionDecl>& runner_options();
// The settings that cannot change a run's numbers, free to differ on --resume (plus "out" and
// "timclr-version"); a job adds its own.
std::set<std::string> runner_resume_free();
// The settings the ranks of one data-parallel job may hold differently (thread counts, what
// rank 0 alone reads or writes); every other must be equal (dist::check_same_settings).
std::set<std::string> rank_free_settings();

// "--precision auto" and "--loss-scale auto" made concrete in a resolved config (resolve_declared
// does it): the precision from the device (default_precision; DataError for cuda where no GPU is
// visible), loss scaling dynamic with fp16 and off otherwise. config.json records the result.
void resolve_precision(nlohmann::json& config);

// --channels-last of a resolved config on `device` (auto: on CUDA).
bool trains_channels_last(const nlohmann::json& config, const torch::Device& device);

// The device this rank trains on (dist::rank_device over the visible CUDA devices: cuda means
// cuda:LOCAL_RANK), made the process's current CUDA device before any tensor or group exists.
// With `deterministic`: cuDNN deterministic and not benchmarking, torch's deterministic
// algorithms (an op without one fails, naming itself), and CUBLAS_WORKSPACE_CONFIG=:4096:8
// unless already set; without it, on cuda, cuDNN benchmarks its algorithms. DataError for another name, or cuda where
// no GPU is there for this rank.
torch::Device select_device(const std::string& name, int local_rank = 0, bool deterministic = false);

// The declarations' defaults overridden by `settings` (keys in `ignored` are skipped). DataError
// "<command> has no option --x" for an undeclared key, and for --threads / --data-threads above
// 4 per core of this machine.
nlohmann::json resolve_declared(const std::vector<OptionDecl>& decls, const nlohmann::json& settings,
                                const std::string& command, const std::set<std::string>& ignored);

// For --resume: every key of `now` (recursing one level into object-valued keys such as
// "learner-options") must equal the one in `saved`, except `free` ones; DataError naming the
// first that differs ("was made with another --tau (0.2 there, 0.5 now)"). A key that `saved`
// lacks is accepted at its value in `before` (resume_defaults of the job's declarations: the
// settings added later, --freeze none, --precision fp32, ...): the run was made by a version
// without that setting, which behaved so.
void check_resume_settings(const std::filesystem::path& run_dir, const nlohmann::json& saved, const nlohmann::json& now,
                           const std::set<std::string>& free, const std::map<std::string, nlohmann::json>& before);

// Rank 0 owns a run directory (`lead`): it takes the directory's lock into `lock` (a second job
// with the same --out fails at once, naming the holder), refuses a directory that holds another
// run unless `resume`, and on --resume checks `settings` against the run's own (all but `free`).
// The other ranks of a data-parallel run only read the directory: nothing happens for them.
void claim_run_directory(std::optional<DirectoryLock>& lock, const std::filesystem::path& run_dir,
                         const std::string& job, bool lead, bool resume, const nlohmann::json& settings,
                         const std::set<std::string>& free, const std::map<std::string, nlohmann::json>& before);

// Refuses a run directory that already holds a run (a checkpoint) unless resuming, and one
// without config.json when resuming. Returns the saved config when resuming.
nlohmann::json check_run_directory(const std::filesystem::path& run_dir, bool resume);

// DataError "<dir>: the <what> fail(s) verification (N problems; run timclr shards verify)"
// listing the first five, when `problems` is not empty.
void throw_if_unverified(const std::filesystem::path& dir, const std::vector<std::string>& problems,
                         const std::string& what);

// A job's place in a data-parallel run: the group (nullptr alone) and the rows of the global
// --batch this rank takes. DataError when --batch does not divide by the world size.
struct JobPlacement {
  std::shared_ptr<dist::Group> group;
  int rank = 0, world_size = 1;
  std::int64_t rank_batch = 0;
  bool lead() const { return rank == 0; }  // the rank that writes the run directory
};
JobPlacement place_job(const dist::LaunchEnv& launch, const torch::Device& device, std::int64_t batch);

// The runner's settings from a resolved job config: the runner_options() rows (RunnerSettings)
// and the job's schedule, with the run directory, the --resume / quiet flags, the device and the
// job's place. The optimiser's kind and the rest are the job's to set.
RunnerConfig runner_config(const nlohmann::json& config, const TrainSchedule& schedule,
                           const std::filesystem::path& run_dir, bool resume, bool quiet, const JobPlacement& place,
                           const torch::Device& device);

}  // namespace timclr::learn
