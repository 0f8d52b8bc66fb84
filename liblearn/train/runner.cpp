#include "liblearn/train/runner.hpp"

#include <chrono>
#include <cmath>
#include <iomanip>
#include <memory>
#include <sstream>

#include "libdata/core/error.hpp"
#include "libdata/core/progress.hpp"
#include "liblearn/train/checkpoint.hpp"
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

double grad_norm(const std::vector<std::pair<std::string, torch::Tensor>>& params) {
  double sq = 0;
  for (const auto& [_, p] : params)
    if (p.grad().defined()) sq += p.grad().pow(2).sum().item<double>();
  return std::sqrt(sq);
}

}  // namespace

Runner::Runner(TrainTask& task, RunnerConfig config) : task_(task), config_(std::move(config)) {
  if (config_.epochs < 1) throw DataError("--epochs must be at least 1");
  if (config_.accumulate < 1) throw DataError("gradient accumulation must be at least 1 batch");
  if (config_.checkpoint_every < 1) throw DataError("--checkpoint-every must be at least 1");
  if (!(config_.lr > 0)) throw DataError("--lr must be positive");
}

RunSummary Runner::run() {
  auto& model = task_.model();
  model.to(config_.device);
  model.train();
  auto params = trainable(model);
  Optimizer optimizer(params, config_.optimizer);

  const std::int64_t bpe = task_.batches_per_epoch();
  if (bpe < config_.accumulate)
    throw DataError("an epoch has " + std::to_string(bpe) + " batches, fewer than one optimiser step needs (" +
                    std::to_string(config_.accumulate) + "): use a smaller --batch or more pairs");
  const std::int64_t steps_per_epoch = bpe / config_.accumulate;
  std::int64_t total = steps_per_epoch * config_.epochs;
  if (config_.max_steps > 0) total = std::min(total, config_.max_steps);
  const auto warmup = static_cast<std::int64_t>(std::llround(config_.warmup_epochs * steps_per_epoch));
  const fs::path ckpt = checkpoint_path(config_.run_dir);

  std::int64_t step = 0;
  const auto save = [&](std::int64_t at) {
    const nlohmann::json meta = {{"step", at}, {"total_steps", total}, {"steps_per_epoch", steps_per_epoch}};
    save_checkpoint(ckpt, model, optimizer.state(), meta);
    if (config_.keep_checkpoints) {
      std::ostringstream name;
      name << "step-" << std::setw(7) << std::setfill('0') << at << ".pt";
      fs::create_directories(config_.run_dir / "checkpoints");
      fs::copy_file(ckpt, config_.run_dir / "checkpoints" / name.str(), fs::copy_options::overwrite_existing);
    }
  };
  const auto restore = [&]() {
    const auto loaded = load_checkpoint(ckpt, model);
    optimizer.load_state(loaded.optimizer_state);
    return loaded.meta.at("step").get<std::int64_t>();
  };
  if (config_.resume && fs::exists(ckpt)) {
    step = restore();
  } else {
    save(0);  // θ at step 0: the retry point before the first periodic checkpoint
  }
  MetricsLog metrics(config_.run_dir / "metrics.jsonl", step);

  Progress progress("train", static_cast<std::size_t>(total), "steps");
  if (config_.quiet) progress.set_interactive(false);
  progress.advance(static_cast<std::size_t>(step));

  RunSummary summary;
  double wait_total = 0, busy_total = 0;
  std::int64_t samples_total = 0;
  bool retried = false;
  const auto start = Clock::now();
  while (step < total) {
    const std::int64_t epoch = step / steps_per_epoch;
    task_.start_epoch(epoch, (step % steps_per_epoch) * config_.accumulate);
    for (; step < total && step / steps_per_epoch == epoch;) {
      const auto t0 = Clock::now();
      StepContext ctx{step, total};
      double wait = 0;
      std::int64_t samples = 0;
      std::vector<std::pair<std::string, double>> terms;
      double loss_value = 0;
      bool finite = true;
      for (std::int64_t a = 0; a < config_.accumulate; ++a) {
        const auto w0 = Clock::now();
        if (!task_.fetch()) throw DataError("the batch source ended before the epoch's last step");
        wait += seconds_since(w0);
        auto out = task_.loss(ctx);
        const double value = out.loss.item<double>();
        finite = finite && std::isfinite(value);
        (out.loss / static_cast<double>(config_.accumulate)).backward();
        samples += task_.batch_samples();
        task_.release();
        loss_value += value / static_cast<double>(config_.accumulate);
        for (std::size_t k = 0; k < out.terms.size(); ++k) {
          const double v = out.terms[k].second.item<double>() / static_cast<double>(config_.accumulate);
          if (a == 0)
            terms.emplace_back(out.terms[k].first, v);
          else
            terms[k].second += v;
        }
      }
      if (!finite) {
        std::ostringstream what;
        what << "non-finite loss at step " << step + 1 << ": loss " << loss_value;
        for (const auto& [n, v] : terms) what << ", " << n << " " << v;
        if (retried) throw DataError(what.str() + " (again after a retry from the last checkpoint)");
        std::cerr << "timclr: " << what.str() << "; retrying once from the last checkpoint\n";
        retried = true;
        optimizer.zero_grad();
        step = restore();
        metrics = MetricsLog(config_.run_dir / "metrics.jsonl", step);
        break;  // restart the epoch loop at the restored position
      }
      const double gnorm = grad_norm(params);
      const double lr = warmup_cosine_lr(config_.lr, step, warmup, total);
      optimizer.step(lr);
      optimizer.zero_grad();
      task_.after_step(ctx);
      ++step;
      const double busy = seconds_since(t0);
      wait_total += wait;
      busy_total += busy;
      samples_total += samples;
      nlohmann::json rec = {{"step", step},
                            {"epoch", epoch},
                            {"loss", loss_value},
                            {"lr", lr},
                            {"grad_norm", gnorm},
                            {config_.unit + "_per_s", static_cast<double>(samples) / busy},
                            {"data_wait", busy > 0 ? wait / busy : 0.0}};
      for (const auto& [n, v] : terms) rec[n] = v;
      for (const auto& [n, v] : task_.scalars(ctx)) rec[n] = v;
      metrics.append(rec);
      summary.last_loss = loss_value;
      progress.advance();
      if (step % config_.checkpoint_every == 0 || step == total) {
        save(step);
        plot_curve(config_.run_dir / "loss.png", metrics.records(), "loss", "training loss (" + config_.unit + ")");
      }
    }
  }
  progress.finish();
  summary.steps = step;
  summary.seconds = seconds_since(start);
  summary.samples_per_second = busy_total > 0 ? static_cast<double>(samples_total) / busy_total : 0;
  summary.data_wait_fraction = busy_total > 0 ? wait_total / busy_total : 0;
  return summary;
}

}  // namespace timclr::learn
