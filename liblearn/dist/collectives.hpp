#pragma once
// The collective operations inside the models, as autograd functions over the current group
// (group.hpp). With no current group each is the single-process operation, so a model is the
// same code in both cases.
//   gather_keys:        every rank's rows, concatenated in rank order, without gradient (MoCo's
//                       keys: the negatives come from the global batch);
//   gather_with_grad:   the same, carrying gradients back: the backward pass sums the gathered
//                       tensor's gradient over ranks and returns this rank's slice (SimCLR's
//                       NT-Xent and Barlow Twins over the global batch);
//   sync_batch_norm:    BatchNorm in training mode over the global batch. Forward: one all-gather
//                       of each rank's per-channel mean and M2 in x's dtype, combined by Chan's
//                       formula (no host read; checked against float64 to 1e-5); backward:
//                       one all-reduce of Σ dy and Σ dy·x̂. The affine parameters' gradients stay
//                       local sums (the gradient all-reduce averages them like every other).
// Every rank must hold the same number of rows (the batch iterators' drop_last guarantees it).
#include <cstdint>

#include <torch/torch.h>

namespace timclr::learn::dist {

torch::Tensor gather_keys(const torch::Tensor& x);
torch::Tensor gather_with_grad(const torch::Tensor& x);
// The position of this rank's first row in a gathered tensor of rows-per-rank `rows`.
std::int64_t gathered_offset(std::int64_t rows);

// x [N, C, ...]; weight and bias [C]. Updates running_mean and running_var (unbiased variance
// over the global batch) like torch's BatchNorm. Falls back to torch::batch_norm when there is no
// current group, where weight and bias may be undefined (affine off); over a group they must be
// defined (BatchNorm passes ones and zeros of its own when its affine is off).
torch::Tensor sync_batch_norm(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                              torch::Tensor& running_mean, torch::Tensor& running_var, double momentum, double eps);

}  // namespace timclr::learn::dist
