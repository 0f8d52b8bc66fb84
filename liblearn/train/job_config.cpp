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
  static const std::vector<OptionDecl> options = {
      {"seed", 0, "seeds the weights, the shuffle and every augmentation", between(0, 9007199254740992.0)},
      {"threads", 0, "libtorch threads (0 = one per core, or OMP_NUM_THREADS)", between(0, 1024)},
      {"data-threads", 1, "augmentation threads, working ahead of the model", between(1, 256)},
      {"checkpoint-every", 100, "optimiser steps between checkpoints", at_least(1)},
      {"log-every", kDefaultLogEvery, "seconds between progress lines when stderr is not a terminal (a log); 0 = none",
       between(0, 86400)},
      {"keep-checkpoints", false, "keep every checkpoint under RUN_DIR/checkpoints/ (not only the last)"},
      {"device", "cpu", "cpu or cuda (cuda needs a libtorch built with it)", one_of({"cpu", "cuda"})},
      {"verify", true, "verify the training data's checksums before training"},
      {"deterministic", false,
       "deterministic cuDNN and algorithms (CUDA: resume bit for bit like on CPU, somewhat slower)"},
      {"sync-bn", true,
       "data-parallel: BatchNorm over the global batch (false: each rank's own batch, no all-reduce per BN layer)"},
      {"precision", "auto",
       "the forward pass's autocast: fp32, bf16 or fp16 (CUDA only); auto: bf16 on a CUDA GPU of compute "
       "capability 8.0 or newer, fp16 on an older one, fp32 on a CPU",
       one_of({"auto", "fp32", "bf16", "fp16"})},
      {"loss-scale", "auto",
       "dynamic loss scaling (PyTorch's GradScaler: skip a step whose gradients overflow and halve the scale): "
       "dynamic or off; auto: dynamic with fp16, off otherwise",
       one_of({"auto", "dynamic", "off"})},
      {"loss-scale-growth-interval", 2000, "dynamic loss scaling: clean steps before the scale doubles",
       between(1, 1e9)},
      {"channels-last", "auto",
       "train with channels-last (NHWC) weights and inputs: auto (on CUDA, where cuDNN's NHWC kernels pay), "
       "true or false; the layout changes how convolutions run, not the checkpoint or export",
       one_of({"auto", "true", "false"})},
  };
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
  const auto layout = c.value("channels-last", std::string("auto"));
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
                 const nlohmann::json& now) {
  if (saved == now) return;
  // A run made before a setting existed ran as its value here.
  if (saved.is_null()) {
    const auto& added = settings_added_since_runs_began();
    if (const auto it = added.find(key); it != added.end() && it->second == now) return;
  }
  const std::string what = key == "cache" ? std::string("cache (its manifest.json changed)") : "--" + key;
  throw DataError("--resume: " + run_dir.string() + " was made with another " + what + " (" +
                  (saved.is_null() ? std::string("unset") : saved.dump()) + " there, " + now.dump() + " now)");
}

}  // namespace

const std::map<std::string, nlohmann::json>& settings_added_since_runs_began() {
  static const std::map<std::string, nlohmann::json> added = {
      {"freeze", "none"},         // finetune --freeze (issue 36)
      {"depth-encoding", "raw"},  // the encoders' --depth-encoding (issue 36; finetune has had it)
      {"precision", "fp32"},      // --precision (issue 38): runs before it had no autocast
      {"loss-scale", "off"},      // --loss-scale (issue 38): nor loss scaling
      {"loss-scale-growth-interval", 2000},
      {"channels-last", "auto"},  // --channels-last (issue 38): NCHW on a CPU, as runs were
  };
  return added;
}

void check_resume_settings(const fs::path& run_dir, const nlohmann::json& saved, const nlohmann::json& now,
                           const std::set<std::string>& free) {
  for (const auto& [k, v] : now.items()) {
    if (free.count(k)) continue;
    const nlohmann::json was = saved.contains(k) ? saved[k] : nlohmann::json();
    if (v.is_object() && k != "cache") {
      for (const auto& [sub, sv] : v.items())
        check_equal(run_dir, sub, was.is_object() && was.contains(sub) ? was[sub] : nlohmann::json(), sv);
      continue;
    }
    check_equal(run_dir, k, was, v);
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

RunnerConfig runner_config(const nlohmann::json& c, const std::filesystem::path& run_dir, bool resume, bool quiet,
                           const JobPlacement& place, const torch::Device& device) {
  RunnerConfig rc;
  rc.run_dir = run_dir;
  rc.epochs = c.at("epochs").get<std::int64_t>();
  rc.max_steps = c.at("max-steps").get<std::int64_t>();
  rc.lr = c.at("lr").get<double>();
  rc.warmup_epochs = c.at("warmup-epochs").get<double>();
  rc.optimizer.weight_decay = c.at("wd").get<double>();
  rc.checkpoint_every = c.at("checkpoint-every").get<std::int64_t>();
  rc.keep_checkpoints = c.at("keep-checkpoints").get<bool>();
  rc.log_every = c.at("log-every").get<double>();
  rc.resume = resume;
  rc.quiet = quiet;
  rc.device = device;
  rc.group = place.group.get();
  rc.sync_batch_norm = c.at("sync-bn").get<bool>();
  rc.precision = parse_precision(c.at("precision").get<std::string>());
  rc.loss_scale.enabled = c.at("loss-scale").get<std::string>() == "dynamic";
  rc.loss_scale.growth_interval = c.at("loss-scale-growth-interval").get<std::int64_t>();
  rc.settings = c;
  rc.settings_free = runner_resume_free();
  return rc;
}

}  // namespace timclr::learn
