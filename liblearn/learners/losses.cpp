#include "liblearn/learners/losses.hpp"

namespace timclr::learn {

namespace F = torch::nn::functional;

torch::Tensor contrastive_loss(const torch::Tensor& q, const torch::Tensor& k, double tau, std::int64_t offset) {
  const auto qn = F::normalize(q, F::NormalizeFuncOptions().dim(1));
  const auto kn = F::normalize(k, F::NormalizeFuncOptions().dim(1));
  const auto logits = torch::mm(qn, kn.t()) / tau;
  const auto labels = torch::arange(q.size(0), torch::TensorOptions().dtype(torch::kLong).device(q.device())) + offset;
  return F::cross_entropy(logits, labels) * (2.0 * tau);
}

torch::Tensor nt_xent_loss(const torch::Tensor& z1, const torch::Tensor& z2, double tau) {
  const auto n = z1.size(0);
  const auto z = F::normalize(torch::cat({z1, z2}, 0), F::NormalizeFuncOptions().dim(1));
  auto logits = torch::mm(z, z.t()) / tau;
  const auto eye = torch::eye(2 * n, torch::TensorOptions().dtype(torch::kBool).device(z.device()));
  logits = logits.masked_fill(eye, -std::numeric_limits<float>::infinity());
  const auto idx = torch::arange(2 * n, torch::TensorOptions().dtype(torch::kLong).device(z.device()));
  const auto labels = torch::remainder(idx + n, 2 * n);
  return F::cross_entropy(logits, labels);
}

torch::Tensor barlow_twins_loss(const torch::Tensor& z1, const torch::Tensor& z2, double lambda_offdiag) {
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
