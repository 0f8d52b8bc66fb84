#include "liblearn/backbones/batch_norm.hpp"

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

}  // namespace timclr::learn
