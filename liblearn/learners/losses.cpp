#include "liblearn/learners/losses.hpp"

#include <limits>

#include "liblearn/dist/collectives.hpp"
#include "liblearn/train/precision.hpp"

namespace timclr::learn {

namespace F = torch::nn::functional;

// Each loss runs in float32 whatever the forward's autocast (train/precision.hpp): its inputs are
// cast up and autocast is off inside.

torch::Tensor contrastive_loss(const torch::Tensor& q_in, const torch::Tensor& k_in, double tau, std::int64_t offset) {
  const FullPrecision fp32;
  const auto q = as_float32(q_in), k = as_float32(k_in);
  const auto qn = F::normalize(q, F::NormalizeFuncOptions().dim(1));
  const auto kn = F::normalize(k, F::NormalizeFuncOptions().dim(1));
  const auto logits = torch::mm(qn, kn.t()) / tau;
  const auto labels = torch::arange(q.size(0), torch::TensorOptions().dtype(torch::kLong).device(q.device())) + offset;
  return F::cross_entropy(logits, labels) * (2.0 * tau);
}

torch::Tensor nt_xent_loss(const torch::Tensor& z1_in, const torch::Tensor& z2_in, double tau) {
  const FullPrecision fp32;
  const auto z1 = as_float32(z1_in), z2 = as_float32(z2_in);
  // Rows of this rank against the columns of every rank: [z1; z2] of the global batch.
  const auto n = z1.size(0);
  const auto a = F::normalize(z1, F::NormalizeFuncOptions().dim(1));
  const auto b = F::normalize(z2, F::NormalizeFuncOptions().dim(1));
  const auto all = torch::cat({dist::gather_with_grad(a), dist::gather_with_grad(b)}, 0);
  const auto big_n = all.size(0) / 2;
  const auto off = dist::gathered_offset(n);
  auto logits = torch::mm(torch::cat({a, b}, 0), all.t()) / tau;
  const auto opts = torch::TensorOptions().dtype(torch::kLong).device(z1.device());
  const auto i = torch::arange(n, opts) + off;
  const auto self = torch::cat({i, i + big_n});
  const auto labels = torch::cat({i + big_n, i});
  logits = logits.scatter(1, self.unsqueeze(1), -std::numeric_limits<float>::infinity());
  return F::cross_entropy(logits, labels);
}

torch::Tensor barlow_twins_loss(const torch::Tensor& local1_in, const torch::Tensor& local2_in, double lambda_offdiag) {
  const FullPrecision fp32;
  const auto local1 = as_float32(local1_in), local2 = as_float32(local2_in);
  // Every rank computes the loss of the whole global batch (the gradient all-reduce then averages
  // W identical losses, each carrying its share back through the gather).
  const auto z1 = dist::gather_with_grad(local1);
  const auto z2 = dist::gather_with_grad(local2);
  const auto n = static_cast<double>(z1.size(0));
  const auto standardise = [](const torch::Tensor& z) {
    const auto mean = z.mean(0, true);
    const auto var = (z - mean).pow(2).mean(0, true);
    return (z - mean) / torch::sqrt(var + 1e-5);
  };
  const auto c = torch::mm(standardise(z1).t(), standardise(z2)) / n;
  const auto diag = torch::diagonal(c);
  const auto on = (1 - diag).pow(2).sum();
  const auto off = c.pow(2).sum() - diag.pow(2).sum();
  return on + lambda_offdiag * off;
}

}  // namespace timclr::learn
