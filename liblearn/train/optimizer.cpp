#include "liblearn/train/optimizer.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "libdata/core/error.hpp"

namespace timclr::learn {

Optimizer::Optimizer(std::vector<std::pair<std::string, torch::Tensor>> params, OptimizerConfig config)
    : config_(std::move(config)), params_(std::move(params)) {
  if (config_.kind != "sgd" && config_.kind != "adamw" && config_.kind != "lars")
    throw DataError("unknown optimizer '" + config_.kind + "' (expected lars, adamw or sgd)");
  std::vector<std::string> names = config_.kind == "adamw" ? std::vector<std::string>{"exp_avg", "exp_avg_sq"}
                                                           : std::vector<std::string>{"momentum_buffer"};
  for (const auto& n : names) {
    auto& v = slots_[n];
    for (const auto& [_, p] : params_) v.push_back(torch::zeros_like(p, torch::MemoryFormat::Contiguous));
  }
}

torch::Tensor& Optimizer::slot(const std::string& name, std::size_t i) { return slots_.at(name)[i]; }

void Optimizer::zero_grad() {
  for (auto& [_, p] : params_)
    if (p.grad().defined()) p.mutable_grad() = torch::Tensor();
}

void Optimizer::step(double lr) {
  torch::NoGradGuard no_grad;
  ++steps_;
  const auto& c = config_;
  for (std::size_t i = 0; i < params_.size(); ++i) {
    auto& p = params_[i].second;
    if (!p.requires_grad() || !p.grad().defined()) continue;
    const auto g = p.grad();
    const bool decays = p.dim() > 1;
    if (c.kind == "sgd") {
      auto d = decays && c.weight_decay != 0 ? g + c.weight_decay * p : g;
      auto& buf = slot("momentum_buffer", i);
      buf.mul_(c.momentum).add_(d);
      p.sub_(c.nesterov ? d + c.momentum * buf : buf, lr);
    } else if (c.kind == "lars") {
      auto d = g;
      if (decays) {
        d = g + c.weight_decay * p;
        const auto pn = p.norm(), dn = d.norm();
        const auto one = torch::ones_like(pn);
        const auto q = torch::where(pn > 0, torch::where(dn > 0, (c.trust * pn / dn), one), one);
        d = d * q;
      }
      auto& buf = slot("momentum_buffer", i);
      buf.mul_(c.momentum).add_(d);
      p.sub_(buf, lr);
    } else {  // adamw
      if (decays) p.mul_(1.0 - lr * c.weight_decay);
      auto& m = slot("exp_avg", i);
      auto& v = slot("exp_avg_sq", i);
      m.mul_(c.beta1).add_(g, 1.0 - c.beta1);
      v.mul_(c.beta2).addcmul_(g, g, 1.0 - c.beta2);
      const double bc1 = 1.0 - std::pow(c.beta1, static_cast<double>(steps_));
      const double bc2 = 1.0 - std::pow(c.beta2, static_cast<double>(steps_));
      const auto denom = (v / bc2).sqrt().add_(c.eps);
      p.addcdiv_(m, denom, -lr / bc1);
    }
  }
}

std::map<std::string, torch::Tensor> Optimizer::state() const {
  std::map<std::string, torch::Tensor> out;
  for (const auto& [slot_name, buffers] : slots_)
    for (std::size_t i = 0; i < params_.size(); ++i) out[slot_name + "/" + params_[i].first] = buffers[i];
  out["step"] = torch::tensor(steps_, torch::kInt64);
  return out;
}

void Optimizer::load_state(const std::map<std::string, torch::Tensor>& state) {
  torch::NoGradGuard no_grad;
  for (auto& [slot_name, buffers] : slots_) {
    for (std::size_t i = 0; i < params_.size(); ++i) {
      const auto key = slot_name + "/" + params_[i].first;
      const auto it = state.find(key);
      if (it == state.end()) throw DataError("optimizer state has no " + key + " (another --optimizer?)");
      if (it->second.sizes() != buffers[i].sizes()) throw DataError("optimizer state " + key + " has another shape");
      buffers[i].copy_(it->second);
    }
  }
  const auto it = state.find("step");
  if (it != state.end() && (it->second.numel() != 1 || it->second.is_floating_point()))
    throw DataError("optimizer state step is not one integer");
  steps_ = it == state.end() ? 0 : it->second.item<std::int64_t>();
  if (steps_ < 0) throw DataError("optimizer state step " + std::to_string(steps_) + " is negative");
}

namespace {
std::string shown(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}
}  // namespace

std::int64_t warmup_steps(double warmup_epochs, std::int64_t steps_per_epoch, std::int64_t epochs, std::int64_t total,
                          std::string& notice) {
  notice.clear();
  const auto planned = static_cast<std::int64_t>(std::llround(warmup_epochs * static_cast<double>(steps_per_epoch)));
  if (planned < total || planned == 0) return planned;
  const auto capped = static_cast<std::int64_t>(std::llround(static_cast<double>(total) * warmup_epochs /
                                                             static_cast<double>(std::max<std::int64_t>(1, epochs))));
  if (capped >= total)
    throw DataError("--warmup-epochs " + shown(warmup_epochs) + " is not shorter than the run (--epochs " +
                    std::to_string(epochs) + "): the learning rate would never reach its base value; give a " +
                    "smaller --warmup-epochs or more --epochs");
  notice = "warm-up of " + std::to_string(planned) + " steps (--warmup-epochs " + shown(warmup_epochs) +
           ") does not fit in this run's " + std::to_string(total) + " steps: capped at " + std::to_string(capped) +
           " steps, the schedule's warm-up fraction (warmup-epochs / epochs) of the run";
  return capped;
}

double warmup_cosine_lr(double base, std::int64_t step, std::int64_t warmup, std::int64_t total) {
  if (warmup > 0 && step < warmup) return base * static_cast<double>(step + 1) / static_cast<double>(warmup);
  const auto span = std::max<std::int64_t>(1, total - warmup);
  const double t = std::min(1.0, static_cast<double>(step - warmup) / static_cast<double>(span));
  return base * 0.5 * (1.0 + std::cos(M_PI * t));
}

}  // namespace timclr::learn
