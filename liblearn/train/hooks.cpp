#include "liblearn/train/hooks.hpp"

#include <iomanip>
#include <iostream>
#include <sstream>

#include "libdata/core/error.hpp"
#include "liblearn/dist/gradient_sync.hpp"
#include "liblearn/train/host_read.hpp"
#include "liblearn/train/optimizer.hpp"

namespace timclr::learn {

void WarmupCosineHook::before_step(LoopState& s) { s.lr = warmup_cosine_lr(base_, s.step, s.warmup, s.total); }

void ProgressHook::before_train(LoopState& s) {
  if (!quiet_) {
    std::ostringstream o;
    for (const auto& line : start_lines_) o << line << "\n";
    std::cerr << o.str() << std::flush;
  }
  progress_.emplace("train", static_cast<std::size_t>(s.total), "steps");
  if (quiet_) {
    progress_->set_interactive(false);
    progress_->set_log_interval(0);
  } else {
    progress_->set_log_interval(log_every_);
  }
  progress_->skip(static_cast<std::size_t>(s.step));
}

void ProgressHook::after_step(LoopState& s) {
  std::ostringstream status;
  status << "epoch " << s.epoch + 1 << "/" << (s.total + s.steps_per_epoch - 1) / s.steps_per_epoch << "  loss "
         << std::setprecision(4) << s.loss << "  lr " << std::setprecision(3) << s.lr;
  progress_->set_status(status.str());
  progress_->advance();
}

void ProgressHook::after_train(LoopState& s) {
  if (!s.finished_before) return progress_->finish();
  if (!quiet_)
    std::cerr << "train: " << run_dir_.string() << " had finished (step " << s.step << " of " << s.total
              << "): nothing left to train\n";
}

void ReplicaCheckHook::after_step(LoopState& s) {
  if (s.checkpoint) dist::check_replicas(group_, model_, "after step " + std::to_string(s.step));
}

void ValidationHook::before_train(LoopState& s) {
  if (lead_) log_.emplace(file_, s.step);
}

void ValidationHook::after_restore(LoopState& s) {
  if (lead_) log_.emplace(file_, s.step);
}

void ValidationHook::run(std::int64_t step) {
  if (lead_) {
    auto scalars = validate_(step);
    scalars["step"] = step;
    log_->append(scalars);
  }
  if (group_ != nullptr) group_->barrier("validation at step " + std::to_string(step));
}

void ValidationHook::after_step(LoopState& s) {
  if (wants_checkpoint(s)) run(s.step);
}

void ValidationHook::after_train(LoopState& s) {
  if (!s.finished_before) return;
  // Killed between its last checkpoint and the validation after it: validate now.
  bool validated = lead_ && !log_->records().empty() && log_->records().back().value("step", -1) == s.total;
  if (group_ != nullptr) {
    auto flag = torch::full({1}, validated ? 1.0 : 0.0, torch::TensorOptions().dtype(torch::kDouble));
    if (device_.is_cuda()) flag = flag.to(device_);
    group_->broadcast(flag, "broadcast of the validation state");
    validated = read_to_host(flag)[0] != 0;
  }
  if (validated) return;
  run(s.total);
  s.validated_now = true;
}

void PlotHook::draw(const LoopState& s) const {
  plot_training(png_, metrics_.records(), scored_ ? scored_->scores() : std::vector<nlohmann::json>{},
                {title_, s.terms});
}

void NonFinitePolicy::retry(const std::string& what) {
  if (retried_) throw DataError(what + " (again after a retry from the last checkpoint)");
  if (lead_) std::cerr << "timclr: " << what << "; retrying once from the last checkpoint\n";
  retried_ = true;
}

}  // namespace timclr::learn
