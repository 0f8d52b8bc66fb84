#include "liblearn/train/job_config.hpp"

#include <algorithm>
#include <cstdlib>
#include <thread>

#include <c10/core/impl/DeviceGuardImplInterface.h>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "liblearn/train/runner.hpp"

namespace timclr::learn {

namespace fs = std::filesystem;

const std::vector<OptionDecl>& runner_options() {
  static const std::vector<OptionDecl> options = declarations(RunnerSettings::settings());
  return options;
}

std::set<std::string> runner_resume_free() {
  return {"threads", "data-threads", "deterministic",  "checkpoint-every", "keep-checkpoints",
          "verify",  "out",          "timclr-version", "log-every"};
}

std::set<std::string> rank_free_settings() {
  return {"threads", "data-threads", "verify", "out", "keep-checkpoints", "log-every"};
}

bool trains_channels_last(const nlohmann::json& c, const torch::Device& device) {
  const auto layout = c.value("channels-last", RunnerSettings().channels_last);
  return layout == "true" || (layout == "auto" && device.is_cuda());
}

void resolve_precision(nlohmann::json& c) {
  if (!c.contains("precision")) return;
  if (c["precision"] == "auto") {
    const bool cuda = c.value("device", std::string("cpu")) == "cuda";
    if (cuda && !torch::cuda::is_available())
      throw DataError("--device cuda: the linked libtorch has no CUDA or no GPU is visible (timclr learn info)");
    c["precision"] = precision_name(default_precision(cuda ? torch::Device(torch::kCUDA, 0) : torch::kCPU));
  }
  if (c.contains("loss-scale") && c["loss-scale"] == "auto")
    c["loss-scale"] = c["precision"] == "fp16" ? "dynamic" : "off";
}

torch::Device select_device(const std::string& name, int local_rank, bool deterministic) {
  const auto visible =
      name == "cuda" && torch::cuda::is_available() ? static_cast<int>(torch::cuda::device_count()) : 0;
  const auto picked = dist::rank_device(name, local_rank, visible);
  if (deterministic) {
    // cuBLAS reads its workspace setting once, at its first handle: before any CUDA work.
    setenv("CUBLAS_WORKSPACE_CONFIG", ":4096:8", /*overwrite=*/0);
    at::globalContext().setDeterministicCuDNN(true);
    at::globalContext().setBenchmarkCuDNN(false);
    at::globalContext().setDeterministicAlgorithms(true, /*warn_only=*/false);
  }
  // cuDNN autotuning: each convolution shape's fastest algorithm, found at its first call (the
  // shapes of a training run are fixed, so it pays at once); not with --deterministic.
  if (picked.cuda && !deterministic) at::globalContext().setBenchmarkCuDNN(true);
  if (!picked.cuda) return torch::kCPU;
  const torch::Device device(torch::kCUDA, static_cast<c10::DeviceIndex>(picked.index));
  // The current device for the whole process (not a scoped guard): NCCL's communicators, the
  // caching allocator and every kernel launched without an explicit device use it.
  c10::impl::getDeviceGuardImpl(c10::DeviceType::CUDA)->setDevice(device);
  return device;
}

nlohmann::json resolve_declared(const std::vector<OptionDecl>& decls, const nlohmann::json& settings,
                                const std::string& command, const std::set<std::string>& ignored) {
  nlohmann::json c = resolve_settings(decls, settings, command, {ignored.begin(), ignored.end()});
  resolve_precision(c);
  // Thread counts beyond the machine only slow a run down (1000 libtorch threads on 2 cores did
  // not finish a 3-second step in 90 s): at most 4 per core.
  const auto cores = std::max(1u, std::thread::hardware_concurrency());
  for (const auto* key : {"threads", "data-threads"}) {
    if (!c.contains(key)) continue;
    const auto n = c[key].get<std::int64_t>();
    if (n > 4 * static_cast<std::int64_t>(cores))
      throw DataError(command + ": --" + key + " " + std::to_string(n) + " is more than 4 per core of this machine (" +
                      std::to_string(cores) + " cores, so at most " + std::to_string(4 * cores) + ")" +
                      (std::string(key) == "threads" ? "; 0 takes them all" : ""));
  }
  return c;
}

namespace {

void check_equal(const fs::path& run_dir, const std::string& key, const nlohmann::json& saved,
                 const nlohmann::json& now, const std::map<std::string, nlohmann::json>& before) {
  if (saved == now) return;
  // A run made before a setting existed ran as its value here.
  if (saved.is_null())
    if (const auto it = before.find(key); it != before.end() && it->second == now) return;
  const std::string what = key == "cache" ? std::string("cache (its manifest.json changed)") : "--" + key;
  throw DataError("--resume: " + run_dir.string() + " was made with another " + what + " (" +
                  (saved.is_null() ? std::string("unset") : saved.dump()) + " there, " + now.dump() + " now)");
}

}  // namespace

void check_resume_settings(const fs::path& run_dir, const nlohmann::json& saved, const nlohmann::json& now,
                           const std::set<std::string>& free, const std::map<std::string, nlohmann::json>& before) {
  for (const auto& [k, v] : now.items()) {
    if (free.count(k)) continue;
    const nlohmann::json was = saved.contains(k) ? saved[k] : nlohmann::json();
    if (v.is_object() && k != "cache") {
      for (const auto& [sub, sv] : v.items())
        check_equal(run_dir, sub, was.is_object() && was.contains(sub) ? was[sub] : nlohmann::json(), sv, before);
      continue;
    }
    check_equal(run_dir, k, was, v, before);
  }
}

nlohmann::json check_run_directory(const fs::path& run_dir, bool resume) {
  const fs::path config_file = run_dir / "config.json";
  if (resume) {
    if (!fs::exists(config_file)) throw DataError(run_dir.string() + ": nothing to resume (no config.json)");
    return read_json(config_file);
  }
  if (fs::exists(checkpoint_path(run_dir)))
    throw DataError(run_dir.string() + " already holds a run: pass --resume to continue it or choose another --out");
  return nullptr;
}

void claim_run_directory(std::optional<DirectoryLock>& lock, const fs::path& run_dir, const std::string& job, bool lead,
                         bool resume, const nlohmann::json& settings, const std::set<std::string>& free,
                         const std::map<std::string, nlohmann::json>& before) {
  if (!lead) return;
  lock.emplace(run_dir, job);
  const auto saved = check_run_directory(run_dir, resume);
  if (resume) check_resume_settings(run_dir, saved, settings, free, before);
}

void throw_if_unverified(const fs::path& dir, const std::vector<std::string>& problems, const std::string& what) {
  if (problems.empty()) return;
  std::string lines;
  for (std::size_t i = 0; i < std::min<std::size_t>(5, problems.size()); ++i) lines += "\n  " + problems[i];
  throw DataError(dir.string() + ": the " + what + " verification (" + std::to_string(problems.size()) +
                  " problems; run timclr shards verify):" + lines);
}

JobPlacement place_job(const dist::LaunchEnv& launch, const torch::Device& device, std::int64_t batch) {
  JobPlacement p;
  p.rank = launch.rank;
  p.world_size = launch.world_size;
  if (batch % launch.world_size != 0)
    throw DataError("--batch " + std::to_string(batch) + " is the global batch and must divide by the world size " +
                    std::to_string(launch.world_size) + " (" + launch.source + ")");
  p.rank_batch = batch / launch.world_size;
  if (launch.distributed()) p.group = dist::join(launch, device);
  return p;
}

RunnerConfig runner_config(const nlohmann::json& c, const TrainSchedule& schedule, const std::filesystem::path& run_dir,
                           bool resume, bool quiet, const JobPlacement& place, const torch::Device& device) {
  const RunnerSettings r = RunnerSettings::of(c);
  RunnerConfig rc;
  rc.run_dir = run_dir;
  rc.epochs = schedule.epochs;
  rc.max_steps = schedule.max_steps;
  rc.lr = schedule.lr;
  rc.warmup_epochs = schedule.warmup_epochs;
  rc.optimizer.weight_decay = schedule.wd;
  rc.checkpoint_every = r.checkpoint_every;
  rc.keep_checkpoints = r.keep_checkpoints;
  rc.log_every = r.log_every;
  rc.resume = resume;
  rc.quiet = quiet;
  rc.device = device;
  rc.group = place.group.get();
  rc.sync_batch_norm = r.sync_bn;
  rc.precision = parse_precision(r.precision);
  rc.loss_scale.enabled = r.loss_scale == "dynamic";
  rc.loss_scale.growth_interval = r.loss_scale_growth_interval;
  rc.settings = c;
  rc.settings_free = runner_resume_free();
  return rc;
}

}  // namespace timclr::learn
