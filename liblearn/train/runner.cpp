#include "liblearn/train/runner.hpp"

#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "libdata/core/error.hpp"
#include "libdata/core/progress.hpp"
#include "liblearn/dist/gradient_sync.hpp"
#include "liblearn/train/checkpoint.hpp"
#include "liblearn/train/hooks.hpp"
#include "liblearn/train/host_read.hpp"
#include "liblearn/train/job_config.hpp"
#include "liblearn/train/metrics_log.hpp"

namespace timclr::learn {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

fs::path checkpoint_path(const fs::path& run_dir) { return run_dir / "checkpoint.pt"; }

namespace {

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::vector<std::pair<std::string, torch::Tensor>> trainable(torch::nn::Module& model) {
  std::vector<std::pair<std::string, torch::Tensor>> out;
  for (const auto& p : model.named_parameters(true))
    if (p.value().requires_grad()) out.emplace_back(p.key(), p.value());
  return out;
}

// The global gradient norm as a float64 scalar on the device (no host read).
torch::Tensor grad_norm(const std::vector<std::pair<std::string, torch::Tensor>>& params) {
  std::vector<torch::Tensor> squares;
  for (const auto& [_, p] : params)
    if (p.grad().defined()) squares.push_back(p.grad().pow(2).sum().to(torch::kDouble));
  if (squares.empty()) return torch::zeros({}, torch::TensorOptions().dtype(torch::kDouble));
  return torch::stack(squares).sum().sqrt();
}

// One optimiser step's losses: the means over its accumulated batches (and over ranks once
// read_step ran). `on_device` holds [loss, terms...] in float64 until the step reads it.
struct StepLosses {
  torch::Tensor on_device;
  double loss = 0;
  std::vector<std::pair<std::string, double>> terms;
  bool finite = true;
  double grad_norm = 0;
  double wait = 0;           // seconds spent waiting for batches
  std::int64_t samples = 0;  // over all ranks
  bool skipped = false;      // loss scaling: the gradients were not finite, so no update
  double loss_scale = 0;     // loss scaling: S after this step
};

// Forward and backward over `accumulate` batches: the gradients of their mean loss. Arms the
// gradient all-reduce before the last backward, so that it overlaps that backward. The forward
// pass runs under the run's autocast, the backward from the (scaled) loss outside it. Reads
// nothing back from the device.
StepLosses accumulate_gradients(TrainTask& task, const StepContext& ctx, const RunnerConfig& config, int world,
                                dist::GradientSync* sync, const LossScaler& scaler) {
  StepLosses s;
  const auto accumulate = config.accumulate;
  const auto n = static_cast<double>(accumulate);
  for (std::int64_t a = 0; a < accumulate; ++a) {
    const auto w0 = Clock::now();
    if (!task.fetch()) throw DataError("the batch source ended before the epoch's last step");
    s.wait += seconds_since(w0);
    LossOutput out;
    {
      const AutocastScope autocast(config.precision, config.device);
      out = task.loss(ctx);
    }
    const auto loss = as_float32(out.loss);
    std::vector<torch::Tensor> parts{loss.detach().to(torch::kDouble)};
    for (const auto& [name, value] : out.terms) {
      parts.push_back(value.detach().to(torch::kDouble));
      if (a == 0) s.terms.emplace_back(name, 0.0);
    }
    const auto mean = torch::stack(parts) / n;
    s.on_device = a == 0 ? mean : s.on_device + mean;
    if (sync != nullptr && a + 1 == accumulate) sync->arm();
    (scaler.scale(loss) / n).backward();
    s.samples += task.batch_samples() * world;
    task.release();
  }
  return s;
}

// The step's one host read: its losses (the means over ranks in a data-parallel run: what one
// process on the global batch gets), whether every rank's loss is finite, and the gradient
// norm of the (already all-reduced) gradients. With loss scaling, `found_inf` (this rank's
// unscale check) joins the same all-reduce, the scale is updated on the device, and the read
// also brings back whether the step is skipped and the new scale.
void read_step(dist::Group* group, const torch::Tensor& gnorm, const torch::Tensor& found_inf, LossScaler& scaler,
               StepLosses& s) {
  auto values = s.on_device;
  auto non_finite = (~torch::isfinite(values.narrow(0, 0, 1))).to(torch::kDouble);
  const bool scaling = scaler.enabled();
  auto found = scaling ? found_inf.to(torch::kDouble).to(values.device()) : torch::Tensor();
  if (group != nullptr) {
    std::vector<torch::Tensor> parts{values, non_finite};
    if (scaling) parts.push_back(found);
    auto all = torch::cat(parts).contiguous();
    group->allreduce_sum(all, "all-reduce of the step's losses");
    values = all.narrow(0, 0, values.size(0)) / group->world_size();
    non_finite = all.narrow(0, values.size(0), 1);
    if (scaling) found = all.narrow(0, values.size(0) + 1, 1);
  }
  std::vector<torch::Tensor> read{values, non_finite, gnorm.to(values.device()).view({1})};
  if (scaling) {
    scaler.update(found.to(scaler.current().device()));
    read.push_back(found);
    read.push_back(scaler.current().to(torch::kDouble).to(values.device()));
  }
  const auto host = read_to_host(torch::cat(read));
  const auto t = s.terms.size();
  s.loss = host[0];
  for (std::size_t k = 0; k < t; ++k) s.terms[k].second = host[k + 1];
  s.finite = host[t + 1] == 0 && std::isfinite(s.loss);
  s.grad_norm = host[t + 2];
  if (scaling) {
    s.skipped = host[t + 3] > 0;
    s.loss_scale = host[t + 4];
  }
}

// "non-finite loss at step N: loss x, term y, ..."
std::string non_finite_message(std::int64_t step, const StepLosses& s) {
  std::ostringstream what;
  what << "non-finite loss at step " << step + 1 << ": loss " << s.loss;
  for (const auto& [n, v] : s.terms) what << ", " << n << " " << v;
  return what.str();
}

// Every rank continues from rank 0's step and weights. DataError when this rank's checkpoint
// put it elsewhere: the run directory must be one that all ranks see.
void join_rank_zero(dist::Group& group, torch::nn::Module& model, std::int64_t step, const fs::path& checkpoint,
                    const torch::Device& device) {
  auto at = torch::full({1}, static_cast<double>(step), torch::TensorOptions().dtype(torch::kDouble));
  if (device.is_cuda()) at = at.to(device);
  group.broadcast(at, "broadcast of the start step");
  const auto zero_step = static_cast<std::int64_t>(read_to_host(at)[0]);
  if (zero_step != step)
    throw DataError("distributed: rank " + std::to_string(group.rank()) + " would start at step " +
                    std::to_string(step) + " but rank 0 at step " + std::to_string(zero_step) + ": " +
                    checkpoint.string() + " must be the same file on every rank (a filesystem all ranks see)");
  dist::broadcast_module(group, model);
  group.barrier("start of training");
}

// The start summary: what will be trained, from where, on what, and where it goes.
std::vector<std::string> start_summary(const RunnerConfig& config, std::vector<std::string> lines,
                                       const std::vector<std::string>& hook_files, std::int64_t step,
                                       std::int64_t total, std::int64_t steps_per_epoch, std::int64_t warmup,
                                       int world) {
  const auto epochs = (total + steps_per_epoch - 1) / steps_per_epoch;
  std::ostringstream steps, device, run;
  steps << "steps: " << total << " (" << epochs << (epochs == 1 ? " epoch" : " epochs") << " of " << steps_per_epoch
        << (config.accumulate > 1 ? ", each step " + std::to_string(config.accumulate) + " batches accumulated" : "")
        << "), warm-up " << warmup << ", lr " << config.lr << " (" << config.optimizer.kind << ")";
  if (step > 0) steps << "; resuming at step " << step;
  device << "device: " << config.device.str() << (world > 1 ? ", " + std::to_string(world) + " ranks" : "") << ", "
         << torch::get_num_threads() << " threads, precision " << precision_name(config.precision)
         << (config.loss_scale.enabled ? " with dynamic loss scaling" : "");
  run << "run: " << config.run_dir.string() << "/ (config.json, checkpoint.pt every " << config.checkpoint_every
      << " steps, metrics.jsonl, metrics.csv, loss.png";
  for (const auto& f : hook_files) run << ", " << f;
  run << ")";
  for (auto* o : {&steps, &device, &run}) lines.push_back(o->str());
  return lines;
}

// The run's length: steps per epoch (DataError when an epoch is shorter than one step), the
// total, and the warm-up.
struct RunShape {
  std::int64_t steps_per_epoch = 1, total = 0, warmup = 0;
};
RunShape run_shape(const RunnerConfig& c, std::int64_t batches_per_epoch, const std::string& unit, bool lead) {
  if (batches_per_epoch < c.accumulate)
    throw DataError("an epoch has " + std::to_string(batches_per_epoch) +
                    " batches, fewer than one optimiser step needs (" + std::to_string(c.accumulate) + ")" +
                    (c.accumulate > 1
                         ? ": lower --nominal-batch to at most " + std::to_string(batches_per_epoch) +
                               " x --batch (it sets how many batches one step accumulates), or use more " + unit
                         : ": use a smaller --batch or more " + unit));
  RunShape r;
  r.steps_per_epoch = batches_per_epoch / c.accumulate;
  r.total = r.steps_per_epoch * c.epochs;
  if (c.max_steps > 0) r.total = std::min(r.total, c.max_steps);
  std::string notice;
  r.warmup = warmup_steps(c.warmup_epochs, r.steps_per_epoch, c.epochs, r.total, notice);
  if (lead && !notice.empty()) std::cerr << "timclr: " << notice << "\n";
  return r;
}

}  // namespace

// What the run summary adds up over the steps of this call.
struct Tally {
  double wait = 0, busy = 0, comm = 0;
  std::int64_t steps = 0, samples = 0, skipped = 0;
};

dist::Group* active_group(const RunnerConfig& config) {
  return config.group != nullptr && config.group->world_size() > 1 ? config.group : nullptr;
}

bool writes_outputs(const RunnerConfig& config) {
  const auto* group = active_group(config);
  return group == nullptr || group->rank() == 0;
}

Runner::Runner(TrainTask& task, RunnerConfig config) : task_(task), config_(std::move(config)) {
  if (config_.epochs < 1) throw DataError("--epochs must be at least 1");
  if (config_.accumulate < 1) throw DataError("gradient accumulation must be at least 1 batch");
  if (config_.checkpoint_every < 1) throw DataError("--checkpoint-every must be at least 1");
  if (!(config_.lr > 0)) throw DataError("--lr must be positive");
}

Runner::~Runner() = default;

void Runner::add_hook(std::unique_ptr<Hook> hook, HookSlot slot) {
  for (const auto* list : {&update_hooks_, &scored_hooks_})
    for (const auto& h : *list)
      if (!hook->name().empty() && h->name() == hook->name())
        throw std::logic_error("Runner::add_hook: two hooks named '" + hook->name() + "'");
  (slot == HookSlot::update ? update_hooks_ : scored_hooks_).push_back(std::move(hook));
}

nlohmann::json Runner::hook_states() const {
  nlohmann::json states;
  for (const auto* list : {&update_hooks_, &scored_hooks_})
    for (const auto& h : *list) {
      auto state = h->checkpoint_state();
      if (state.is_null()) continue;
      if (h->name().empty()) throw std::logic_error("Runner: a hook with checkpoint state has no name");
      states[h->name()] = std::move(state);
    }
  return states;
}

void Runner::restore_hooks(const nlohmann::json& states, std::int64_t step) {
  for (const auto* list : {&update_hooks_, &scored_hooks_})
    for (const auto& h : *list) {
      const bool held = states.is_object() && !h->name().empty() && states.contains(h->name());
      h->restore_state(held ? states[h->name()] : nlohmann::json(), step);
    }
}

std::vector<Hook*> Runner::order_hooks(std::vector<std::unique_ptr<Hook>>& own, bool lead, dist::Group* group,
                                       std::vector<std::string> start_lines,
                                       const std::function<void(std::int64_t)>& save) {
  std::vector<Hook*> order;
  for (auto& h : update_hooks_) order.push_back(h.get());
  auto add = [&](std::unique_ptr<Hook> h) {
    own.push_back(std::move(h));
    order.push_back(own.back().get());
  };
  MetricsHook* metrics = nullptr;
  if (lead) {
    auto m = std::make_unique<MetricsHook>(config_.run_dir);
    metrics = m.get();
    add(std::move(m));
    add(std::make_unique<ProgressHook>(std::move(start_lines), config_.quiet, config_.log_every, config_.run_dir));
  }
  if (group != nullptr) add(std::make_unique<ReplicaCheckHook>(*group, task_.model()));
  add(std::make_unique<CheckpointHook>(save));
  const Hook* scored = nullptr;
  for (auto& h : scored_hooks_) {
    order.push_back(h.get());
    if (scored == nullptr && !h->writes().empty()) scored = h.get();
  }
  if (lead)
    add(std::make_unique<PlotHook>(config_.run_dir / "loss.png", "training loss (" + task_.unit() + ")", *metrics,
                                   scored));
  metrics_ = metrics;
  return order;
}

RunSummary Runner::run() {
  auto* group = active_group(config_);
  const dist::ScopedGroup current(group, config_.sync_batch_norm);
  const bool lead = writes_outputs(config_);
  const int world = group != nullptr ? group->world_size() : 1;
  auto& model = task_.model();
  model.to(config_.device);
  model.train();
  auto params = trainable(model);
  Optimizer optimizer(params, config_.optimizer);
  std::optional<dist::GradientSync> sync;
  if (group != nullptr) {
    std::vector<torch::Tensor> tensors;
    for (const auto& [_, p] : params) tensors.push_back(p);
    sync.emplace(*group, tensors, config_.bucket_bytes);
  }
  const RunShape shape = run_shape(config_, task_.batches_per_epoch(), task_.unit(), lead);
  check_precision(config_.precision, config_.device);
  LossScaler scaler(config_.loss_scale, config_.device);
  const RunCheckpoint checkpoints(config_, model, optimizer, scaler, shape.total, shape.steps_per_epoch, lead);
  LoopState state;
  state.total = shape.total;
  state.steps_per_epoch = shape.steps_per_epoch;
  state.warmup = shape.warmup;
  if (config_.resume && !fs::exists(checkpoint_path(config_.run_dir)))
    throw DataError("--resume: " + config_.run_dir.string() +
                    " has no checkpoint.pt (the run stopped before its first checkpoint): run the same command "
                    "without --resume to start it");
  const auto restore = [&] {
    nlohmann::json states;
    const auto at = checkpoints.restore(&states);
    restore_hooks(states, at);
    return at;
  };
  const auto save = [&](std::int64_t at) { checkpoints.save(at, hook_states()); };
  if (config_.resume) state.step = restore();
  if (!config_.resume) save(0);  // θ at step 0: the retry point before the first periodic checkpoint
  if (group != nullptr) join_rank_zero(*group, model, state.step, checkpoint_path(config_.run_dir), config_.device);
  std::vector<std::string> files;
  for (const auto* list : {&update_hooks_, &scored_hooks_})
    for (const auto& h : *list)
      if (!h->writes().empty()) files.push_back(h->writes());
  std::vector<std::unique_ptr<Hook>> own;
  const auto hooks = order_hooks(own, lead, group,
                                 start_summary(config_, task_.start_lines(), files, state.step, shape.total,
                                               shape.steps_per_epoch, shape.warmup, world),
                                 save);
  for (auto* h : hooks) h->before_train(state);
  Tally tally;
  NonFinitePolicy non_finite(lead);
  const std::uint64_t bytes_at_start = group != nullptr ? group->allreduce_bytes() : 0;
  const auto start = Clock::now();
  while (state.step < shape.total) {
    state.epoch = state.step / shape.steps_per_epoch;
    task_.start_epoch(state.epoch, (state.step % shape.steps_per_epoch) * config_.accumulate);
    while (state.step < shape.total && state.step / shape.steps_per_epoch == state.epoch) {
      state.lr = config_.lr;  // a schedule hook's before_step sets this step's
      for (auto* h : hooks) h->before_step(state);
      if (!train_step(state, tally, params, optimizer, scaler, group, sync ? &*sync : nullptr, non_finite, world)) {
        state.step = restore();
        for (auto* h : hooks) h->after_restore(state);
        break;  // restart the epoch loop at the restored position
      }
      state.checkpoint = state.step % config_.checkpoint_every == 0 || state.step == shape.total;
      for (const auto* h : hooks) state.checkpoint = state.checkpoint || h->wants_checkpoint(state);
      for (auto* h : hooks) h->after_step(state);
    }
  }
  state.finished_before = tally.steps == 0 && state.step == shape.total;
  for (auto* h : hooks) h->after_train(state);
  if (group != nullptr) group->barrier("end of training");  // no rank leaves while another still reduces
  return summary(state, tally, world, group, bytes_at_start, seconds_since(start));
}

// One optimiser step: forward and backward over the accumulated batches, the one host read, the
// non-finite policy (false: restore and go on), the update, and the step's metrics record.
bool Runner::train_step(LoopState& state, Tally& tally,
                        const std::vector<std::pair<std::string, torch::Tensor>>& params, Optimizer& optimizer,
                        LossScaler& scaler, dist::Group* group, dist::GradientSync* sync, NonFinitePolicy& non_finite,
                        int world) {
  const auto t0 = Clock::now();
  const StepContext ctx{state.step, state.total};
  StepLosses losses = accumulate_gradients(task_, ctx, config_, world, sync, scaler);
  const double comm = group != nullptr ? sync->finish() : 0.0;
  torch::Tensor found_inf;
  if (scaler.enabled()) {
    std::vector<torch::Tensor> grads;
    for (const auto& [_, p] : params) grads.push_back(p.grad());
    found_inf = scaler.unscale(grads);
  }
  read_step(group, grad_norm(params), found_inf, scaler, losses);
  if (!losses.finite) {
    non_finite.retry(non_finite_message(state.step, losses));
    optimizer.zero_grad();
    if (group != nullptr) group->barrier("retry from the last checkpoint");
    return false;
  }
  const double lr = state.lr;
  if (!losses.skipped) optimizer.step(lr);
  optimizer.zero_grad();
  if (!losses.skipped) task_.after_step(ctx);
  if (group != nullptr && !config_.sync_batch_norm) dist::broadcast_buffers(*group, task_.model());
  ++state.step;
  const double busy = seconds_since(t0);
  tally.wait += losses.wait;
  tally.busy += busy;
  tally.comm += comm;
  ++tally.steps;
  tally.samples += losses.samples;
  tally.skipped += losses.skipped ? 1 : 0;
  state.loss = losses.loss;
  state.skipped = losses.skipped;
  state.record = {{"step", state.step},
                  {"epoch", state.epoch},
                  {"loss", losses.loss},
                  {"lr", lr},
                  {"grad_norm", losses.grad_norm},
                  {task_.unit() + "_per_s", static_cast<double>(losses.samples) / busy},
                  {"data_wait", busy > 0 ? losses.wait / busy : 0.0}};
  for (const auto& [n, v] : losses.terms) state.record[n] = v;
  for (const auto& [n, v] : task_.scalars(ctx)) state.record[n] = v;
  if (group != nullptr) state.record["comm_wait"] = busy > 0 ? comm / busy : 0.0;
  if (scaler.enabled()) {
    state.record["loss_scale"] = losses.loss_scale;
    state.record["skipped"] = losses.skipped ? 1 : 0;
  }
  if (state.terms.empty())
    for (const auto& [n, _] : losses.terms) state.terms.push_back(n);
  return true;
}

RunSummary Runner::summary(const LoopState& state, const Tally& tally, int world, dist::Group* group,
                           std::uint64_t bytes_at_start, double seconds) const {
  RunSummary s;
  s.last_loss = state.loss;
  if (state.finished_before && metrics_ != nullptr && !metrics_->records().empty())
    s.last_loss = metrics_->records().back().value("loss", 0.0);
  s.steps = state.step;
  s.total_steps = state.total;
  s.steps_run = tally.steps;
  s.world_size = world;
  s.skipped_steps = tally.skipped;
  if (tally.steps > 0) {
    s.comm_wait_per_step = tally.comm / static_cast<double>(tally.steps);
    if (group != nullptr)
      s.comm_bytes_per_step =
          static_cast<double>(group->allreduce_bytes() - bytes_at_start) / static_cast<double>(tally.steps);
  }
  s.seconds = seconds;
  s.samples_per_second = tally.busy > 0 ? static_cast<double>(tally.samples) / tally.busy : 0;
  s.data_wait_fraction = tally.busy > 0 ? tally.wait / tally.busy : 0;
  return s;
}

}  // namespace timclr::learn
