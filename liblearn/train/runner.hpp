#pragma once
// The one training loop both stages share (Detectron2's "one loop plus hooks" in small): a
// TrainTask supplies batches and losses; the runner owns the optimiser, gradient accumulation,
// the checkpoints (atomic, every N steps and at the end, with exact resume), metrics.jsonl,
// loss.png, the progress line, and the non-finite-loss policy. What a job adds to the loop it
// registers as hooks (add_hook): its learning-rate schedule, the detector's EMA, validation.
//
// Exactness: a step's batch is a pure function of (seed, epoch, batch index) in the tasks, and
// the checkpoint holds every tensor that changes during training plus the optimiser state, so
// a resumed run (same threads) reproduces the uninterrupted run's losses bit for bit.
//
// Data parallel (config.group set, world size > 1): every rank runs this loop on its slice of
// each global batch; the group is current for the run (SyncBatchNorm and gathered negatives see
// the global batch), rank 0's weights are broadcast at the start, gradients are averaged in
// buckets overlapping the backward pass (dist/gradient_sync.hpp), and the losses logged are the
// averages over ranks. Only rank 0 writes checkpoints, metrics and the plot, and prints progress;
// a resumed run reads the checkpoint on every rank (the run directory must be on a filesystem
// all ranks see, as torchrun and Slurm jobs have), and the ranks check they resumed at the same
// step.
//
// Mixed precision (precision.hpp): the task's loss() runs inside an autocast scope of
// config.precision; backward and the update run outside it, on float32 parameters. With
// config.loss_scale enabled (loss_scaler.hpp) the backward pass starts from loss × S, the
// gradients are unscaled (after the all-reduce, before the norm and the optimiser), and a step
// whose gradients are not finite while its loss is is skipped: no update, no after_step, the
// schedule moves on, S shrinks, and metrics.jsonl marks it "skipped": 1. A non-finite loss
// itself stays the non-finite policy's (a retry from the last checkpoint, then an error).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "liblearn/dist/group.hpp"
#include "liblearn/train/loss_scaler.hpp"
#include "liblearn/train/optimizer.hpp"
#include "liblearn/train/precision.hpp"
#include "liblearn/train/runner_settings.hpp"
#include "liblearn/train/step.hpp"

namespace timclr::learn {

class TrainTask {
 public:
  virtual ~TrainTask() = default;
  // Everything trained and checkpointed (parameters that require grad are optimised).
  virtual torch::nn::Module& model() = 0;
  virtual std::int64_t batches_per_epoch() const = 0;
  // The next batches come from `epoch`, starting at batch `first_batch`.
  virtual void start_epoch(std::int64_t epoch, std::int64_t first_batch) = 0;
  // Waits for the next batch of the epoch (timed by the runner as data wait); false after the last.
  virtual bool fetch() = 0;
  // Loss of the fetched batch (training mode); the samples it holds.
  virtual LossOutput loss(const StepContext& ctx) = 0;
  virtual std::int64_t batch_samples() const = 0;
  // What batch_samples() counts ("pairs", "images": the rate's unit and the error messages').
  virtual std::string unit() const { return "samples"; }
  // The task's own lines of the start summary (its data, holdout, model), before the runner's.
  virtual std::vector<std::string> start_lines() const { return {}; }
  // Called after backward: the batch's buffers may be reused.
  virtual void release() {}
  // The learner's own part of an optimiser step, after the update (a momentum encoder); not
  // called for a step that loss scaling skipped.
  virtual void after_step(const StepContext& /*ctx*/) {}
  virtual std::vector<std::pair<std::string, double>> scalars(const StepContext& /*ctx*/) const { return {}; }
};

struct RunnerConfig {
  std::filesystem::path run_dir;
  std::int64_t epochs = 1;
  std::int64_t max_steps = 0;  // stop after this many steps in total (0 = all epochs)
  double lr = 0.1;
  double warmup_epochs = 0;
  OptimizerConfig optimizer;
  std::int64_t accumulate = 1;          // batches per optimiser step (nominal batch = batch × accumulate)
  std::int64_t checkpoint_every = 100;  // optimiser steps; a checkpoint is also written at 0 and at the end
  bool keep_checkpoints = false;        // also keep checkpoints/step-NNNNNNN.pt for every checkpoint
  bool resume = false;
  bool quiet = false;                   // no start summary and no progress line (the final summary stays)
  double log_every = kDefaultLogEvery;  // seconds between progress lines when stderr is not a terminal (0 = none)
  torch::Device device = torch::kCPU;
  Precision precision = Precision::fp32;  // the forward pass's autocast (fp32: none)
  LossScaleConfig loss_scale;             // dynamic loss scaling (off unless enabled)
  dist::Group* group = nullptr;           // data-parallel group (nullptr = one process)
  bool sync_batch_norm = true;            // with a group: BatchNorm over the global batch
  std::size_t bucket_bytes = 25u << 20;   // gradient all-reduce bucket size
  // The job's resolved settings, copied into every checkpoint; on --resume they must equal the
  // checkpoint's copy except `settings_free` (a hand-edited config.json is refused, naming the
  // first difference). Null: no check.
  nlohmann::json settings;
  std::set<std::string> settings_free;
  std::map<std::string, nlohmann::json> settings_before;  // resume_defaults of the job's declarations
};

// The data-parallel group a run trains in (nullptr: one process, also for a group of one), and
// whether this process is the one that writes (rank 0): what a job's hooks are made with.
dist::Group* active_group(const RunnerConfig& config);
bool writes_outputs(const RunnerConfig& config);

// Where a job's hook runs among the runner's own. The order of a step's hooks is: the `update`
// hooks (right after the optimiser update: the EMA), metrics, progress, the replica check, the
// checkpoint, the `scored` hooks (after the checkpoint: validation scores its weights), the
// plot. Within a slot, hooks run in the order added; before_step runs in the same order.
enum class HookSlot { update, scored };

struct RunSummary {
  std::int64_t steps = 0;        // the step the run is at now
  std::int64_t total_steps = 0;  // of the whole run
  std::int64_t steps_run = 0;    // by this call (0: the run had finished before)
  double last_loss = 0;
  double seconds = 0;
  double samples_per_second = 0;
  double data_wait_fraction = 0;
  int world_size = 1;
  double comm_wait_per_step = 0;   // seconds a step waited for gradient all-reduces (mean)
  double comm_bytes_per_step = 0;  // bytes this rank all-reduced per step (mean)
  std::int64_t skipped_steps = 0;  // by this call: steps loss scaling skipped (non-finite gradients)
};

// The checkpoint file of a run directory.
std::filesystem::path checkpoint_path(const std::filesystem::path& run_dir);

struct LoopState;
class Hook;
class MetricsHook;
class NonFinitePolicy;
class Optimizer;
struct Tally;
namespace dist {
class GradientSync;
}

class Runner {
 public:
  Runner(TrainTask& task, RunnerConfig config);
  ~Runner();
  // Adds a job's hook (before run()); a hook that carries state must have a name of its own.
  void add_hook(std::unique_ptr<Hook> hook, HookSlot slot);
  // Trains to the end (or resumes to it). DataError on a non-finite loss that a retry from the
  // last checkpoint did not cure (naming the step and every loss term). The loop itself is the
  // step and the hooks (train/hooks.hpp), in HookSlot's order.
  RunSummary run();

 private:
  // The runner's hooks around the job's, in HookSlot's order (the runner's own are owned by `own`).
  std::vector<Hook*> order_hooks(std::vector<std::unique_ptr<Hook>>& own, bool lead, dist::Group* group,
                                 std::vector<std::string> start_lines, const std::function<void(std::int64_t)>& save);
  // The job's hooks' states, for a checkpoint; and handing a checkpoint's back.
  nlohmann::json hook_states() const;
  void restore_hooks(const nlohmann::json& states, std::int64_t step);
  bool train_step(LoopState& state, Tally& tally, const std::vector<std::pair<std::string, torch::Tensor>>& params,
                  Optimizer& optimizer, LossScaler& scaler, dist::Group* group, dist::GradientSync* sync,
                  NonFinitePolicy& non_finite, int world);
  RunSummary summary(const LoopState& state, const Tally& tally, int world, dist::Group* group,
                     std::uint64_t bytes_at_start, double seconds) const;
  TrainTask& task_;
  RunnerConfig config_;
  std::vector<std::unique_ptr<Hook>> update_hooks_, scored_hooks_;
  const MetricsHook* metrics_ = nullptr;
};

}  // namespace timclr::learn
