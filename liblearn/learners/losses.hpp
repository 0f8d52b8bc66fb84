#pragma once
// The contrastive losses of the learners, as pure functions of their inputs (tested against
// PyTorch in Python on the same tensors: tests/learn/reference_test.cpp with tests/learn/reference.py).
#include <torch/torch.h>

namespace timclr::learn {

// MoCo v3 / TimCLR L_CL(q, k) (docs/method.md): cross-entropy of (q̂ · k̂ᵀ / τ) against the diagonal,
// times 2τ; q̂, k̂ L2-normalised rows. `k` carries no gradient (the caller passes momentum keys).
// In data-parallel training `k` is the all-gathered global batch and `offset` this rank's first
// row in it, so the positive of q row i is k row offset + i.
torch::Tensor contrastive_loss(const torch::Tensor& q, const torch::Tensor& k, double tau, std::int64_t offset = 0);

// SimCLR's NT-Xent over two views z1, z2 [N, D]: the 2N normalised rows, cosine similarity / τ,
// self-similarity excluded, positive of row i is its other view; mean over the 2N rows. In
// data-parallel training (a current dist group) the columns are the global batch's 2N' rows,
// gathered with gradient, and the rows this rank's 2N: the mean over ranks is the global loss.
torch::Tensor nt_xent_loss(const torch::Tensor& z1, const torch::Tensor& z2, double tau);

// Barlow Twins: each embedding standardised over the batch (biased variance, eps 1e-5 as a
// BatchNorm without affine), C = z1ᵀ z2 / N, loss = Σ_i (1 − C_ii)² + λ Σ_{i≠j} C_ij². In
// data-parallel training z1 and z2 are first gathered (with gradient) into the global batch.
torch::Tensor barlow_twins_loss(const torch::Tensor& z1, const torch::Tensor& z2, double lambda_offdiag);

}  // namespace timclr::learn
