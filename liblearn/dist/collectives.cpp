#include "liblearn/dist/collectives.hpp"

#include "liblearn/dist/group.hpp"

namespace timclr::learn::dist {

namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

Group& group_or_throw() {
  auto* g = current_group();
  TORCH_CHECK(g != nullptr, "timclr: a distributed collective ran without a current group");
  return *g;
}

struct GatherWithGrad : torch::autograd::Function<GatherWithGrad> {
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& x) {
    ctx->saved_data["rows"] = x.size(0);
    return group_or_throw().all_gather(x, "all-gather of the projections");
  }
  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    auto& g = group_or_throw();
    const auto rows = ctx->saved_data["rows"].toInt();
    auto sum = grads[0].contiguous().clone();
    g.allreduce_sum(sum, "all-reduce of the gathered projections' gradient");
    return {sum.narrow(0, rows * g.rank(), rows)};
  }
};

std::vector<std::int64_t> reduce_dims(const torch::Tensor& x) {
  std::vector<std::int64_t> dims{0};
  for (std::int64_t d = 2; d < x.dim(); ++d) dims.push_back(d);
  return dims;
}

std::vector<std::int64_t> channel_shape(const torch::Tensor& x) {
  std::vector<std::int64_t> shape(static_cast<std::size_t>(x.dim()), 1);
  shape[1] = x.size(1);
  return shape;
}

struct SyncBatchNorm : torch::autograd::Function<SyncBatchNorm> {
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& x, const torch::Tensor& weight,
                               const torch::Tensor& bias, torch::Tensor running_mean, torch::Tensor running_var,
                               double momentum, double eps) {
    const auto c = x.size(1);
    const auto dims = reduce_dims(x);
    auto& group = group_or_throw();
    // Each rank's per-channel mean and M2 (sum of squared deviations) in x's own precision, then
    // Chan's pairwise combination over the gathered ranks: no E[x²] − E[x]² cancellation, so
    // float32 statistics hold to ~1e-6 even far from zero. Every rank holds the same number of
    // rows (the batch iterators' drop_last), so the global count is known on the host and no
    // value is read back from the device.
    const double local = static_cast<double>(x.numel() / c);
    const double n = local * group.world_size();
    const auto var_mean = torch::var_mean(x, dims, /*unbiased=*/false, /*keepdim=*/false);
    const auto stats = torch::cat({std::get<1>(var_mean), std::get<0>(var_mean) * local}).unsqueeze(0);
    const auto all = group.all_gather(stats.contiguous(), "all-gather of BatchNorm statistics");  // [W, 2C]
    const auto means = all.narrow(1, 0, c);
    const auto mean = means.mean(0);
    const auto var = ((all.narrow(1, c, c).sum(0) + (means - mean).pow(2).sum(0) * local) / n).clamp_min(0);
    const auto shape = channel_shape(x);
    const auto invstd = (var + eps).rsqrt();
    const auto xhat = (x - mean.view(shape)) * invstd.view(shape);
    {
      torch::NoGradGuard no_grad;
      running_mean.mul_(1 - momentum).add_(mean.to(running_mean.scalar_type()), momentum);
      running_var.mul_(1 - momentum).add_((var * (n / std::max(n - 1, 1.0))).to(running_var.scalar_type()), momentum);
    }
    ctx->save_for_backward({xhat, invstd, weight});
    ctx->saved_data["n"] = n;
    auto y = xhat;
    if (weight.defined()) y = y * weight.view(shape) + bias.view(shape);
    return y;
  }
  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto& xhat = saved[0];
    const auto& invstd = saved[1];
    const auto& weight = saved[2];
    const double n = ctx->saved_data["n"].toDouble();
    const auto& dy = grads[0];
    const auto c = xhat.size(1);
    const auto dims = reduce_dims(xhat);
    const auto shape = channel_shape(xhat);
    const auto local_dy = dy.sum(dims);
    const auto local_dy_xhat = (dy * xhat).sum(dims);
    auto sums = torch::cat({local_dy, local_dy_xhat}).contiguous();
    group_or_throw().allreduce_sum(sums, "all-reduce of BatchNorm gradients");
    auto scale = invstd;
    if (weight.defined()) scale = scale * weight;
    const auto dx = scale.view(shape) *
                    (dy - (sums.narrow(0, 0, c) / n).view(shape) - xhat * (sums.narrow(0, c, c) / n).view(shape));
    torch::Tensor dweight, dbias;
    if (weight.defined()) {
      dweight = local_dy_xhat;
      dbias = local_dy;
    }
    return {dx, dweight, dbias, torch::Tensor(), torch::Tensor(), torch::Tensor(), torch::Tensor()};
  }
};

}  // namespace

torch::Tensor gather_keys(const torch::Tensor& x) {
  auto* g = current_group();
  if (g == nullptr) return x;
  return g->all_gather(x.detach(), "all-gather of the keys");
}

torch::Tensor gather_with_grad(const torch::Tensor& x) {
  if (current_group() == nullptr) return x;
  return GatherWithGrad::apply(x);
}

std::int64_t gathered_offset(std::int64_t rows) {
  auto* g = current_group();
  return g == nullptr ? 0 : rows * g->rank();
}

torch::Tensor sync_batch_norm(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                              torch::Tensor& running_mean, torch::Tensor& running_var, double momentum, double eps) {
  if (batch_norm_group() == nullptr)
    return torch::batch_norm(x, weight, bias, running_mean, running_var, true, momentum, eps,
                             at::globalContext().userEnabledCuDNN());
  // An autograd function takes defined tensors only: BatchNorm passes its identity affine.
  TORCH_CHECK(weight.defined() && bias.defined(), "sync_batch_norm over a group needs a weight and a bias");
  // Under a bf16 / fp16 autocast the moments, their all-gather and the normalisation run in
  // float32 (the input is cast up, its gradient back down by autograd), as PyTorch's SyncBatchNorm
  // keeps its statistics in float32 for half inputs.
  const bool low = x.scalar_type() == torch::kBFloat16 || x.scalar_type() == torch::kHalf;
  return SyncBatchNorm::apply(low ? x.to(torch::kFloat) : x, weight, bias, running_mean, running_var, momentum, eps);
}

}  // namespace timclr::learn::dist
