#include "liblearn/backbones/batch_norm.hpp"

#include <memory>
#include <vector>

#include "liblearn/dist/collectives.hpp"
#include "liblearn/dist/group.hpp"

namespace timclr::learn {

BatchNormImpl::BatchNormImpl(BatchNormOptions o) : options(o) {
  if (options.affine) {
    weight = register_parameter("weight", torch::ones({options.features}));
    bias = register_parameter("bias", torch::zeros({options.features}));
  }
  running_mean = register_buffer("running_mean", torch::zeros({options.features}));
  running_var = register_buffer("running_var", torch::ones({options.features}));
  num_batches_tracked = register_buffer("num_batches_tracked", torch::zeros({}, torch::kLong));
}

void BatchNormImpl::reset_running_stats() {
  torch::NoGradGuard no_grad;
  running_mean.zero_();
  running_var.fill_(1);
  num_batches_tracked.zero_();
}

torch::Tensor BatchNormImpl::forward(const torch::Tensor& x) {
  TORCH_CHECK(x.dim() == 2 || x.dim() == 4, "BatchNorm expects [N, C] or [N, C, H, W], got ", x.sizes());
  if (folded) {
    TORCH_CHECK(!is_training(), "a BatchNorm folded into its conv cannot train (load the model again)");
    return x;
  }
  TORCH_CHECK(x.size(1) == options.features, "BatchNorm(", options.features, ") got ", x.size(1), " channels");
  if (!is_training())
    return torch::batch_norm(x, weight, bias, running_mean, running_var, false, options.momentum, options.eps,
                             at::globalContext().userEnabledCuDNN());
  {
    torch::NoGradGuard no_grad;
    num_batches_tracked.add_(1);
  }
  if (options.affine || dist::batch_norm_group() == nullptr)
    return dist::sync_batch_norm(x, weight, bias, running_mean, running_var, options.momentum, options.eps);
  if (!identity_weight_.defined() || identity_weight_.device() != x.device() ||
      identity_weight_.scalar_type() != x.scalar_type()) {
    identity_weight_ = torch::ones({options.features}, x.options().requires_grad(false));
    identity_bias_ = torch::zeros({options.features}, x.options().requires_grad(false));
  }
  return dist::sync_batch_norm(x, identity_weight_, identity_bias_, running_mean, running_var, options.momentum,
                               options.eps);
}

int fold_batch_norms(torch::nn::Module& model) {
  torch::NoGradGuard no_grad;
  int count = 0;
  std::vector<std::shared_ptr<torch::nn::Module>> parents = model.modules(/*include_self=*/false);
  parents.insert(parents.begin(), std::shared_ptr<torch::nn::Module>(&model, [](torch::nn::Module*) {}));
  for (const auto& parent : parents) {
    torch::nn::Conv2dImpl* conv = nullptr;
    for (const auto& child : parent->children()) {
      auto* bn = child->as<BatchNorm>();
      if (bn && conv && !bn->folded && conv->weight.size(0) == bn->options.features) {
        const auto w = conv->weight.to(torch::kDouble);
        const auto scale =
            (bn->options.affine ? bn->weight.to(torch::kDouble) : torch::ones_like(bn->running_var, torch::kDouble)) /
            (bn->running_var.to(torch::kDouble) + bn->options.eps).sqrt();
        const auto shift = bn->options.affine ? bn->bias.to(torch::kDouble) : torch::zeros_like(scale);
        const auto b = conv->bias.defined() ? conv->bias.to(torch::kDouble) : torch::zeros_like(scale);
        const auto folded_w = w * scale.view({-1, 1, 1, 1});
        const auto folded_b = (b - bn->running_mean.to(torch::kDouble)) * scale + shift;
        conv->weight.copy_(folded_w);
        if (conv->bias.defined())
          conv->bias.copy_(folded_b);
        else  // the registered "bias" stays undefined (see the header); forward reads this member
          conv->bias = folded_b.to(conv->weight.dtype());
        bn->folded = true;
        ++count;
      }
      conv = child->as<torch::nn::Conv2d>();
    }
  }
  return count;
}

}  // namespace timclr::learn
