#include "liblearn/train/runner.hpp"

#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "libdata/core/error.hpp"
#include "libdata/core/progress.hpp"
#include "liblearn/dist/gradient_sync.hpp"
#include "liblearn/train/checkpoint.hpp"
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
};

// Forward and backward over `accumulate` batches: the gradients of their mean loss. Arms the
// gradient all-reduce before the last backward, so that it overlaps that backward. Reads
// nothing back from the device.
StepLosses accumulate_gradients(TrainTask& task, const StepContext& ctx, std::int64_t accumulate, int world,
                                dist::GradientSync* sync) {
  StepLosses s;
  const auto n = static_cast<double>(accumulate);
  for (std::int64_t a = 0; a < accumulate; ++a) {
    const auto w0 = Clock::now();
    if (!task.fetch()) throw DataError("the batch source ended before the epoch's last step");
    s.wait += seconds_since(w0);
    auto out = task.loss(ctx);
    std::vector<torch::Tensor> parts{out.loss.detach().to(torch::kDouble)};
    for (const auto& [name, value] : out.terms) {
      parts.push_back(value.detach().to(torch::kDouble));
      if (a == 0) s.terms.emplace_back(name, 0.0);
    }
    const auto mean = torch::stack(parts) / n;
    s.on_device = a == 0 ? mean : s.on_device + mean;
    if (sync != nullptr && a + 1 == accumulate) sync->arm();
    (out.loss / n).backward();
    s.samples += task.batch_samples() * world;
    task.release();
  }
  return s;
}

// The step's one host read: its losses (the means over ranks in a data-parallel run: what one
// process on the global batch gets), whether every rank's loss is finite, and the gradient
// norm of the (already all-reduced) gradients.
void read_step(dist::Group* group, const torch::Tensor& gnorm, StepLosses& s) {
  auto values = s.on_device;
  auto non_finite = (~torch::isfinite(values.narrow(0, 0, 1))).to(torch::kDouble);
  if (group != nullptr) {
    auto all = torch::cat({values, non_finite}).contiguous();
    group->allreduce_sum(all, "all-reduce of the step's losses");
    values = all.narrow(0, 0, values.size(0)) / group->world_size();
    non_finite = all.narrow(0, values.size(0), 1);
  }
  const auto host = read_to_host(torch::cat({values, non_finite, gnorm.to(values.device()).view({1})}));
  s.loss = host[0];
  for (std::size_t k = 0; k < s.terms.size(); ++k) s.terms[k].second = host[k + 1];
  s.finite = host[s.terms.size() + 1] == 0 && std::isfinite(s.loss);
  s.grad_norm = host[s.terms.size() + 2];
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

// The run's checkpoint (save_checkpoint: atomic), and with keep_checkpoints a copy as
// checkpoints/step-NNNNNNN.pt.
void write_checkpoint(const RunnerConfig& config, const torch::nn::Module& model, const Optimizer& optimizer,
                      const nlohmann::json& meta) {
  const fs::path file = checkpoint_path(config.run_dir);
  save_checkpoint(file, model, optimizer.state(), meta);
  if (!config.keep_checkpoints) return;
  std::ostringstream name;
  name << "step-" << std::setw(7) << std::setfill('0') << meta.at("step").get<std::int64_t>() << ".pt";
  fs::create_directories(config.run_dir / "checkpoints");
  fs::copy_file(file, config.run_dir / "checkpoints" / name.str(), fs::copy_options::overwrite_existing);
}

// The start summary: what will be trained, from where, on what, and where it goes.
void print_start(const RunnerConfig& config, std::int64_t step, std::int64_t total, std::int64_t steps_per_epoch,
                 std::int64_t warmup, int world) {
  std::ostringstream o;
  for (const auto& line : config.start_lines) o << line << "\n";
  const auto epochs = (total + steps_per_epoch - 1) / steps_per_epoch;
  o << "steps: " << total << " (" << epochs << (epochs == 1 ? " epoch" : " epochs") << " of " << steps_per_epoch
    << (config.accumulate > 1 ? ", each step " + std::to_string(config.accumulate) + " batches accumulated" : "")
    << "), warm-up " << warmup << ", lr " << config.lr << " (" << config.optimizer.kind << ")";
  if (step > 0) o << "; resuming at step " << step;
  o << "\n";
  o << "device: " << config.device.str() << (world > 1 ? ", " + std::to_string(world) + " ranks" : "") << ", "
    << torch::get_num_threads() << " threads\n";
  const auto dir = config.run_dir.string();
  o << "run: " << dir << "/ (config.json, checkpoint.pt every " << config.checkpoint_every
    << " steps, metrics.jsonl, metrics.csv, loss.png" << (config.validate ? ", val.jsonl" : "") << ")\n";
  std::cerr << o.str() << std::flush;
}

}  // namespace

Runner::Runner(TrainTask& task, RunnerConfig config) : task_(task), config_(std::move(config)) {
  if (config_.epochs < 1) throw DataError("--epochs must be at least 1");
  if (config_.accumulate < 1) throw DataError("gradient accumulation must be at least 1 batch");
  if (config_.checkpoint_every < 1) throw DataError("--checkpoint-every must be at least 1");
  if (!(config_.lr > 0)) throw DataError("--lr must be positive");
  if (config_.validate_every < 0) throw DataError("--val-every must be at least 0");
}

RunSummary Runner::run() {
  auto* group = config_.group != nullptr && config_.group->world_size() > 1 ? config_.group : nullptr;
  const dist::ScopedGroup current(group, config_.sync_batch_norm);
  const bool lead = group == nullptr || group->rank() == 0;  // the rank that writes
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

  const std::int64_t bpe = task_.batches_per_epoch();
  if (bpe < config_.accumulate)
    throw DataError("an epoch has " + std::to_string(bpe) + " batches, fewer than one optimiser step needs (" +
                    std::to_string(config_.accumulate) + ")" +
                    (config_.accumulate > 1
                         ? ": lower --nominal-batch to at most " + std::to_string(bpe) +
                               " x --batch (it sets how many batches one step accumulates), or use more " + config_.unit
                         : ": use a smaller --batch or more " + config_.unit));
  const std::int64_t steps_per_epoch = bpe / config_.accumulate;
  std::int64_t total = steps_per_epoch * config_.epochs;
  if (config_.max_steps > 0) total = std::min(total, config_.max_steps);
  std::string warmup_notice;
  const auto warmup = warmup_steps(config_.warmup_epochs, steps_per_epoch, config_.epochs, total, warmup_notice);
  if (lead && !warmup_notice.empty()) std::cerr << "timclr: " << warmup_notice << "\n";
  const fs::path ckpt = checkpoint_path(config_.run_dir);

  std::int64_t step = 0;
  const auto save = [&](std::int64_t at) {
    if (!lead) return;
    nlohmann::json meta = {{"step", at}, {"total_steps", total}, {"steps_per_epoch", steps_per_epoch}};
    if (!config_.settings.is_null()) meta["settings"] = config_.settings;
    write_checkpoint(config_, model, optimizer, meta);
  };
  const auto restore = [&]() {
    const auto loaded = load_checkpoint(ckpt, model);
    const auto& meta = loaded.meta;
    if (!meta.contains("step") || !meta["step"].is_number_integer())
      throw DataError(ckpt.string() + ": the checkpoint records no step");
    const auto at = meta["step"].get<std::int64_t>();
    if (at < 0 || at > total)
      throw DataError(ckpt.string() + ": its step " + std::to_string(at) + " is outside this run's 0.." +
                      std::to_string(total) + " steps (a damaged file, or another run's checkpoint?)");
    if (meta.contains("steps_per_epoch") && meta["steps_per_epoch"] != steps_per_epoch)
      throw DataError(ckpt.string() + ": made with " + meta["steps_per_epoch"].dump() +
                      " steps per epoch, this run has " + std::to_string(steps_per_epoch) +
                      " (another --batch, --nominal-batch or cache?)");
    if (meta.contains("settings") && !config_.settings.is_null()) {
      try {
        check_resume_settings(config_.run_dir, meta["settings"], config_.settings, config_.settings_free);
      } catch (const DataError& e) {
        throw DataError(ckpt.string() + ": the run's settings now differ from those its checkpoint was saved with (" +
                        e.what() + "); was config.json edited? Restore it, or start a new run");
      }
    }
    try {
      optimizer.load_state(loaded.optimizer_state);
    } catch (const DataError& e) {
      throw DataError(ckpt.string() + ": " + e.what());
    }
    return at;
  };
  if (config_.resume && !fs::exists(ckpt))
    throw DataError("--resume: " + config_.run_dir.string() +
                    " has no checkpoint.pt (the run stopped before its first checkpoint): run the same command "
                    "without --resume to start it");
  if (config_.resume) {
    step = restore();
  } else {
    save(0);  // θ at step 0: the retry point before the first periodic checkpoint
  }
  if (group != nullptr) join_rank_zero(*group, model, step, ckpt, config_.device);
  std::optional<MetricsLog> metrics;
  if (lead) metrics.emplace(config_.run_dir / "metrics.jsonl", step);

  std::optional<MetricsLog> val_log;
  if (lead && config_.validate) val_log.emplace(config_.run_dir / "val.jsonl", step);
  if (lead && !config_.quiet) print_start(config_, step, total, steps_per_epoch, warmup, world);

  std::optional<Progress> progress;
  if (lead) {
    progress.emplace("train", static_cast<std::size_t>(total), "steps");
    if (config_.quiet)
      progress->set_interactive(false), progress->set_log_interval(0);
    else
      progress->set_log_interval(config_.log_every);
    progress->skip(static_cast<std::size_t>(step));
  }
  std::vector<std::string> terms;
  const auto replot = [&] {
    plot_training(config_.run_dir / "loss.png", metrics->records(),
                  val_log ? val_log->records() : std::vector<nlohmann::json>{},
                  {"training loss (" + config_.unit + ")", terms});
  };
  const auto validate = [&](std::int64_t at) {
    if (lead) {
      auto scalars = config_.validate(at);
      scalars["step"] = at;
      val_log->append(scalars);
    }
    if (group != nullptr) group->barrier("validation at step " + std::to_string(at));
  };

  RunSummary summary;
  double wait_total = 0, busy_total = 0, comm_total = 0;
  const std::uint64_t bytes_at_start = group != nullptr ? group->allreduce_bytes() : 0;
  std::int64_t steps_run = 0;
  std::int64_t samples_total = 0;
  bool retried = false;
  const auto start = Clock::now();
  while (step < total) {
    const std::int64_t epoch = step / steps_per_epoch;
    task_.start_epoch(epoch, (step % steps_per_epoch) * config_.accumulate);
    for (; step < total && step / steps_per_epoch == epoch;) {
      const auto t0 = Clock::now();
      StepContext ctx{step, total};
      StepLosses losses = accumulate_gradients(task_, ctx, config_.accumulate, world, sync ? &*sync : nullptr);
      const double comm = group != nullptr ? sync->finish() : 0.0;
      read_step(group, grad_norm(params), losses);
      if (!losses.finite) {
        const std::string what = non_finite_message(step, losses);
        if (retried) throw DataError(what + " (again after a retry from the last checkpoint)");
        if (lead) std::cerr << "timclr: " << what << "; retrying once from the last checkpoint\n";
        retried = true;
        optimizer.zero_grad();
        if (group != nullptr) group->barrier("retry from the last checkpoint");
        step = restore();
        if (lead) metrics.emplace(config_.run_dir / "metrics.jsonl", step);
        if (lead && val_log) val_log.emplace(config_.run_dir / "val.jsonl", step);
        break;  // restart the epoch loop at the restored position
      }
      const double lr = warmup_cosine_lr(config_.lr, step, warmup, total);
      optimizer.step(lr);
      optimizer.zero_grad();
      task_.after_step(ctx);
      if (group != nullptr && !config_.sync_batch_norm) dist::broadcast_buffers(*group, model);
      ++step;
      const double busy = seconds_since(t0);
      wait_total += losses.wait;
      busy_total += busy;
      comm_total += comm;
      ++steps_run;
      samples_total += losses.samples;
      nlohmann::json rec = {{"step", step},
                            {"epoch", epoch},
                            {"loss", losses.loss},
                            {"lr", lr},
                            {"grad_norm", losses.grad_norm},
                            {config_.unit + "_per_s", static_cast<double>(losses.samples) / busy},
                            {"data_wait", busy > 0 ? losses.wait / busy : 0.0}};
      for (const auto& [n, v] : losses.terms) rec[n] = v;
      for (const auto& [n, v] : task_.scalars(ctx)) rec[n] = v;
      if (group != nullptr) rec["comm_wait"] = busy > 0 ? comm / busy : 0.0;
      summary.last_loss = losses.loss;
      if (lead) metrics->append(rec);
      if (terms.empty())
        for (const auto& [n, _] : losses.terms) terms.push_back(n);
      if (lead) {
        std::ostringstream status;
        status << "epoch " << epoch + 1 << "/" << (total + steps_per_epoch - 1) / steps_per_epoch << "  loss "
               << std::setprecision(4) << losses.loss << "  lr " << std::setprecision(3) << lr;
        progress->set_status(status.str());
        progress->advance();
      }
      const bool validating =
          config_.validate && ((config_.validate_every > 0 && step % config_.validate_every == 0) || step == total);
      if (step % config_.checkpoint_every == 0 || step == total || validating) {
        if (group != nullptr) dist::check_replicas(*group, model, "after step " + std::to_string(step));
        save(step);
        if (validating) validate(step);
        if (lead) replot();
      }
    }
  }
  const bool finished_before = steps_run == 0 && step == total;
  if (finished_before && config_.validate) {
    // Killed between its last checkpoint and the validation after it: validate now.
    bool validated = false;
    if (lead) validated = !val_log->records().empty() && val_log->records().back().value("step", -1) == total;
    if (group != nullptr) {
      auto flag = torch::full({1}, validated ? 1.0 : 0.0, torch::TensorOptions().dtype(torch::kDouble));
      if (config_.device.is_cuda()) flag = flag.to(config_.device);
      group->broadcast(flag, "broadcast of the validation state");
      validated = read_to_host(flag)[0] != 0;
    }
    if (!validated) {
      validate(total);
      if (lead) replot();
    }
  }
  if (progress) {
    if (finished_before) {
      if (!config_.quiet)
        std::cerr << "train: " << config_.run_dir.string() << " had finished (step " << step << " of " << total
                  << "): nothing left to train\n";
    } else {
      progress->finish();
    }
  }
  if (group != nullptr) group->barrier("end of training");  // no rank leaves while another still reduces
  if (finished_before && lead && !metrics->records().empty())
    summary.last_loss = metrics->records().back().value("loss", 0.0);
  summary.steps = step;
  summary.total_steps = total;
  summary.steps_run = steps_run;
  summary.world_size = world;
  if (steps_run > 0) {
    summary.comm_wait_per_step = comm_total / static_cast<double>(steps_run);
    if (group != nullptr)
      summary.comm_bytes_per_step =
          static_cast<double>(group->allreduce_bytes() - bytes_at_start) / static_cast<double>(steps_run);
  }
  summary.seconds = seconds_since(start);
  summary.samples_per_second = busy_total > 0 ? static_cast<double>(samples_total) / busy_total : 0;
  summary.data_wait_fraction = busy_total > 0 ? wait_total / busy_total : 0;
  return summary;
}

}  // namespace timclr::learn
