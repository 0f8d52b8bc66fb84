#include "liblearn/train/loss_scaler.hpp"

#include <limits>
#include <map>

#include "libdata/core/error.hpp"

namespace timclr::learn {

LossScaler::LossScaler(LossScaleConfig config, const torch::Device& device) : config_(config), device_(device) {
  if (!(config_.init_scale > 0) || !(config_.growth > 1) || !(config_.backoff > 0 && config_.backoff < 1) ||
      config_.growth_interval < 1)
    throw DataError(
        "loss scaling: the initial scale must be positive, growth above 1, backoff in (0, 1) and the "
        "growth interval at least 1 step");
  const auto f = torch::TensorOptions().dtype(torch::kFloat).device(device);
  scale_ = torch::full({1}, config_.init_scale, f);
  growth_tracker_ = torch::zeros({1}, torch::TensorOptions().dtype(torch::kInt).device(device));
}

torch::Tensor LossScaler::scale(const torch::Tensor& loss) const {
  if (!config_.enabled) return loss;
  return loss * scale_.to(loss.scalar_type()).squeeze();
}

torch::Tensor LossScaler::unscale(const std::vector<torch::Tensor>& grads) const {
  auto found_inf = torch::zeros({1}, torch::TensorOptions().dtype(torch::kFloat).device(device_));
  if (!config_.enabled) return found_inf;
  const auto inv_scale = scale_.to(torch::kDouble).reciprocal().to(torch::kFloat);
  std::vector<torch::Tensor> defined;
  for (const auto& g : grads)
    if (g.defined()) defined.push_back(g);
  if (defined.empty()) return found_inf;
  if (device_.is_cuda()) {
    at::_amp_foreach_non_finite_check_and_unscale_(defined, found_inf, inv_scale);
    return found_inf;
  }
  // The fused kernel's arithmetic: g ← g · (1/S) (the inverse rounded to float32, as there), and
  // found_inf ← 1 when any gradient is not finite.
  std::vector<torch::Tensor> bad;
  bad.reserve(defined.size());
  std::map<at::ScalarType, torch::Tensor> inv_scale_as;  // one conversion per gradient dtype
  for (auto& g : defined) {
    bad.push_back(torch::logical_not(torch::isfinite(g)).any().view({1}));
    auto& factor = inv_scale_as[g.scalar_type()];
    if (!factor.defined()) factor = inv_scale.to(g.scalar_type());
    g.mul_(factor);
  }
  found_inf = torch::cat(bad).any().to(torch::kFloat).view({1});
  return found_inf;
}

void LossScaler::update(const torch::Tensor& found_inf) {
  if (!config_.enabled) return;
  if (device_.is_cuda()) {
    // The fused kernel takes found_inf as float32 on the scale's device (the runner's all-reduce
    // carries it in float64).
    const auto found = found_inf.to(scale_.device(), torch::kFloat).view({1});
    at::_amp_update_scale_(scale_, growth_tracker_, found, config_.growth, config_.backoff, config_.growth_interval);
    return;
  }
  // _amp_update_scale_'s rule: on found_inf, S ← S·backoff and the counter ← 0; else the counter
  // + 1, and when it reaches the interval S ← S·growth (kept only if finite in float32) and the
  // counter ← 0.
  torch::NoGradGuard no_grad;
  const auto found = found_inf.to(torch::kFloat) > 0;
  const auto successful = growth_tracker_ + 1;
  const auto due = torch::logical_and(torch::logical_not(found), successful >= config_.growth_interval);
  const auto grown = scale_ * static_cast<float>(config_.growth);
  const auto grow_ok = torch::logical_and(due, torch::isfinite(grown));
  auto next = torch::where(found, scale_ * static_cast<float>(config_.backoff), torch::where(grow_ok, grown, scale_));
  auto counter = torch::where(torch::logical_or(found, due), torch::zeros_like(successful), successful);
  scale_.copy_(next);
  growth_tracker_.copy_(counter);
}

std::map<std::string, torch::Tensor> LossScaler::state() const {
  if (!config_.enabled) return {};
  return {{"amp/scale", scale_.clone()}, {"amp/growth_tracker", growth_tracker_.clone()}};
}

void LossScaler::load_state(const std::map<std::string, torch::Tensor>& state) {
  const auto s = state.find("amp/scale"), g = state.find("amp/growth_tracker");
  if (s == state.end() && g == state.end()) return;
  if (s == state.end() || g == state.end() || s->second.numel() != 1 || g->second.numel() != 1)
    throw DataError("the checkpoint's loss scale is incomplete (amp/scale and amp/growth_tracker, one value each)");
  scale_.copy_(s->second.to(torch::kFloat).view({1}));
  growth_tracker_.copy_(g->second.to(torch::kInt).view({1}));
}

}  // namespace timclr::learn
