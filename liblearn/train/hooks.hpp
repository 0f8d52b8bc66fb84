#pragma once
// The training loop's hooks (in the spirit of Detectron2's HookBase): everything the loop does
// besides the step itself. The runner owns the loop and the order (runner.hpp: its own hooks
// and the slots where a job's hooks go); Runner::run calls, hook by hook in that order,
//   before_train  once, after the run is placed (resumed or at step 0);
//   before_step   before each optimiser step (a schedule sets state.lr: the step uses it);
//   after_step    after each optimiser step (state.checkpoint says whether this step writes
//                 a checkpoint; hooks after CheckpointHook see it written; state.skipped: loss
//                 scaling skipped the update);
//   after_restore when a non-finite loss put the run back at its last checkpoint;
//   after_train   once, at the end (state.finished_before: the run had ended before this call).
// wants_checkpoint lets a hook ask for a checkpoint at a step (validation scores its weights).
//
// A hook with state of its own names itself (name()) and returns it from checkpoint_state():
// the runner writes it into every checkpoint (meta "hooks"/<name>) and hands it back through
// restore_state() whenever the run is placed at a checkpoint (--resume, a retry), so that a
// resumed run continues exactly. A hook holds no state that is not there or in the model.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "libdata/core/progress.hpp"
#include "liblearn/dist/group.hpp"
#include "liblearn/train/metrics_log.hpp"

namespace timclr::learn {

struct LoopState {
  std::int64_t step = 0;  // optimiser steps done
  std::int64_t total = 0, steps_per_epoch = 1, warmup = 0;
  std::int64_t epoch = 0;          // of the step just taken
  double loss = 0, lr = 0;         // of the step just taken
  nlohmann::json record;           // its metrics record
  std::vector<std::string> terms;  // the loss terms' names, once a step ran
  bool checkpoint = false;         // this step writes a checkpoint
  bool skipped = false;            // loss scaling skipped this step's update (non-finite gradients)
  bool finished_before = false;    // after_train: nothing was left to train
  bool validated_now = false;      // after_train: a validation ran there
};

class Hook {
 public:
  virtual ~Hook() = default;
  virtual void before_train(LoopState& /*state*/) {}
  virtual void before_step(LoopState& /*state*/) {}
  virtual bool wants_checkpoint(const LoopState& /*state*/) const { return false; }
  virtual void after_step(LoopState& /*state*/) {}
  virtual void after_restore(LoopState& /*state*/) {}
  virtual void after_train(LoopState& /*state*/) {}
  // The hook's key in the checkpoint's "hooks" (required when checkpoint_state is not null).
  virtual std::string name() const { return {}; }
  // What the hook must carry into a checkpoint (null: nothing).
  virtual nlohmann::json checkpoint_state() const { return nullptr; }
  // The state the checkpoint at `step` carried (null when it carried none: an older checkpoint).
  virtual void restore_state(const nlohmann::json& /*state*/, std::int64_t /*step*/) {}
  // Records drawn beside the training loss in loss.png (validation's AP), and the file of the
  // run directory they are kept in, named in the start summary.
  virtual std::vector<nlohmann::json> scores() const { return {}; }
  virtual std::string writes() const { return {}; }
};

// The learning rate: linear warm-up over state.warmup steps, then cosine decay to 0 at
// state.total (optimizer.hpp's warmup_cosine_lr), from `base`. A run without a schedule hook
// trains at its constant --lr.
class WarmupCosineHook : public Hook {
 public:
  explicit WarmupCosineHook(double base) : base_(base) {}
  void before_step(LoopState& s) override;

 private:
  double base_;
};

// metrics.jsonl and metrics.csv: a record per step; on a resume or a retry the records after the
// run's step are dropped first.
class MetricsHook : public Hook {
 public:
  explicit MetricsHook(std::filesystem::path run_dir) : file_(std::move(run_dir) / "metrics.jsonl") {}
  void before_train(LoopState& s) override { log_.emplace(file_, s.step); }
  void after_step(LoopState& s) override { log_->append(s.record); }
  void after_restore(LoopState& s) override { log_.emplace(file_, s.step); }
  const std::vector<nlohmann::json>& records() const { return log_->records(); }

 private:
  std::filesystem::path file_;
  std::optional<MetricsLog> log_;
};

// The start summary, then the progress line (a terminal) or a line every `log_every` seconds (a
// log), and the final line; "had finished" when nothing was left. `quiet`: only the final line.
class ProgressHook : public Hook {
 public:
  ProgressHook(std::vector<std::string> start_lines, bool quiet, double log_every, std::filesystem::path run_dir)
      : start_lines_(std::move(start_lines)), quiet_(quiet), log_every_(log_every), run_dir_(std::move(run_dir)) {}
  void before_train(LoopState& s) override;
  void after_step(LoopState& s) override;
  void after_train(LoopState& s) override;

 private:
  std::vector<std::string> start_lines_;
  bool quiet_;
  double log_every_;
  std::filesystem::path run_dir_;
  std::optional<Progress> progress_;
};

// Every rank's weights checksummed at each checkpoint; all ranks stop if they ever differ.
class ReplicaCheckHook : public Hook {
 public:
  ReplicaCheckHook(dist::Group& group, torch::nn::Module& model) : group_(group), model_(model) {}
  void after_step(LoopState& s) override;

 private:
  dist::Group& group_;
  torch::nn::Module& model_;
};

// The checkpoint at each checkpoint step (`save` writes it; a no-op on ranks that do not write).
class CheckpointHook : public Hook {
 public:
  explicit CheckpointHook(std::function<void(std::int64_t step)> save) : save_(std::move(save)) {}
  void after_step(LoopState& s) override {
    if (s.checkpoint) save_(s.step);
  }

 private:
  std::function<void(std::int64_t)> save_;
};

// Validation every `every` steps (0: only at the end) and at the end, on the writing rank, of
// the checkpoint just written; val.jsonl gets {"step", scalars...}. A run that had ended without
// its last validation (killed between them) is validated in after_train. With a group, every
// rank waits for it (and learns from rank 0 whether it is due).
class ValidationHook : public Hook {
 public:
  using Validate = std::function<nlohmann::json(std::int64_t step)>;
  ValidationHook(Validate validate, std::int64_t every, std::filesystem::path run_dir, bool lead, dist::Group* group,
                 torch::Device device)
      : validate_(std::move(validate)),
        every_(every),
        file_(std::move(run_dir) / "val.jsonl"),
        lead_(lead),
        group_(group),
        device_(device) {}
  void before_train(LoopState& s) override;
  bool wants_checkpoint(const LoopState& s) const override {
    return (every_ > 0 && s.step % every_ == 0) || s.step == s.total;
  }
  void after_step(LoopState& s) override;
  void after_restore(LoopState& s) override;
  void after_train(LoopState& s) override;
  std::vector<nlohmann::json> records() const { return log_ ? log_->records() : std::vector<nlohmann::json>{}; }
  std::vector<nlohmann::json> scores() const override { return records(); }
  std::string writes() const override { return "val.jsonl"; }

 private:
  void run(std::int64_t step);
  Validate validate_;
  std::int64_t every_;
  std::filesystem::path file_;
  bool lead_;
  dist::Group* group_;
  torch::Device device_;
  std::optional<MetricsLog> log_;
};

// loss.png redrawn at each checkpoint (and after a validation at the end), with the scores of
// `scored` (a ValidationHook's AP; null: none).
class PlotHook : public Hook {
 public:
  PlotHook(std::filesystem::path png, std::string title, const MetricsHook& metrics, const Hook* scored)
      : png_(std::move(png)), title_(std::move(title)), metrics_(metrics), scored_(scored) {}
  void after_step(LoopState& s) override {
    if (s.checkpoint) draw(s);
  }
  void after_train(LoopState& s) override {
    if (s.validated_now) draw(s);
  }

 private:
  void draw(const LoopState& s) const;
  std::filesystem::path png_;
  std::string title_;
  const MetricsHook& metrics_;
  const Hook* scored_;
};

// The non-finite-loss policy: the first non-finite step is retried from the last checkpoint
// (retry returns, with a notice on the writing rank); a second one is a DataError naming both.
class NonFinitePolicy {
 public:
  explicit NonFinitePolicy(bool lead) : lead_(lead) {}
  void retry(const std::string& what);

 private:
  bool lead_;
  bool retried_ = false;
};

}  // namespace timclr::learn
