#pragma once
// Mixed precision for training: which dtype the forward pass runs in, and the scopes that set it.
//   fp32  no autocast: the numbers are those of a build without this file, bit for bit
//   bf16  libtorch's autocast casts the forward's convolutions and matmuls to bfloat16 (CPU and
//         CUDA); bfloat16 has float32's range, so no loss scaling is needed
//   fp16  autocast to float16, CUDA only (libtorch's CPU autocast has bfloat16 alone); its
//         range is small, so it goes with dynamic loss scaling (loss_scaler.hpp)
// Parameters, gradients, optimiser state, BN running statistics and the EMA stay float32
// whatever the precision: autocast changes what ops compute in, not what tensors are stored in.
// The losses themselves (contrastive logits and their log-softmax, the detector's BCE and IoU
// terms) run in float32 inside a FullPrecision scope, stricter than PyTorch's op lists (whose
// CPU list leaves log_softmax in bfloat16).
#include <string>

#include <torch/torch.h>

namespace timclr::learn {

enum class Precision { fp32, bf16, fp16 };

// "fp32" | "bf16" | "fp16"; DataError naming --precision for anything else ("auto" included:
// resolve it first with default_precision).
Precision parse_precision(const std::string& name);
std::string precision_name(Precision p);

// What "--precision auto" means on `device`: bf16 on a CUDA GPU of compute capability 8.0 or
// newer (Ampere, Hopper), fp16 on an older one, fp32 on a CPU (the CPU's bfloat16 is slower
// than float32 without AVX-512 BF16 / AMX, and the CPU is where runs are made to be compared).
Precision default_precision(const torch::Device& device);

// DataError when `device` cannot train at `p`: fp16 on a CPU, bf16 on a CUDA GPU older than 8.0.
void check_precision(Precision p, const torch::Device& device);

// The CUDA compute capability of `device` as major * 10 + minor (0 when this libtorch has no CUDA).
int cuda_compute_capability(const torch::Device& device);

// Autocast of `device`'s type to `p` for the scope (nothing at fp32); the previous state comes
// back at its end, and the cast-weight cache is cleared when the outermost scope closes (as
// torch.autocast's __exit__ does).
class AutocastScope {
 public:
  AutocastScope(Precision p, const torch::Device& device);
  ~AutocastScope();
  AutocastScope(const AutocastScope&) = delete;
  AutocastScope& operator=(const AutocastScope&) = delete;

 private:
  bool active_ = false, cuda_ = false, was_enabled_ = false;
  at::ScalarType was_dtype_ = at::kFloat;
};

// No autocast on any device for the scope (the losses): float32 in, float32 out.
class FullPrecision {
 public:
  FullPrecision();
  ~FullPrecision();
  FullPrecision(const FullPrecision&) = delete;
  FullPrecision& operator=(const FullPrecision&) = delete;

 private:
  bool cpu_, cuda_;
};

// `t` as float32 when it is a lower-precision float (bfloat16, float16); otherwise `t` itself.
torch::Tensor as_float32(const torch::Tensor& t);

}  // namespace timclr::learn
