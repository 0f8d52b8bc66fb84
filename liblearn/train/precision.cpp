#include "liblearn/train/precision.hpp"

#include <ATen/autocast_mode.h>

#ifdef TIMCLR_TORCH_CUDA
#include <ATen/cuda/CUDAContext.h>
#endif

#include "libdata/core/error.hpp"

namespace timclr::learn {

Precision parse_precision(const std::string& name) {
  if (name == "fp32") return Precision::fp32;
  if (name == "bf16") return Precision::bf16;
  if (name == "fp16") return Precision::fp16;
  throw DataError("--precision '" + name + "': expected fp32, bf16 or fp16 (or auto)");
}

std::string precision_name(Precision p) {
  switch (p) {
    case Precision::bf16:
      return "bf16";
    case Precision::fp16:
      return "fp16";
    case Precision::fp32:
      break;
  }
  return "fp32";
}

int cuda_compute_capability(const torch::Device& device) {
#ifdef TIMCLR_TORCH_CUDA
  if (device.is_cuda() && torch::cuda::is_available()) {
    const auto* props = at::cuda::getDeviceProperties(device.has_index() ? device.index() : 0);
    return props->major * 10 + props->minor;
  }
#else
  (void)device;
#endif
  return 0;
}

Precision default_precision(const torch::Device& device) {
  if (!device.is_cuda()) return Precision::fp32;
  return cuda_compute_capability(device) >= 80 ? Precision::bf16 : Precision::fp16;
}

void check_precision(Precision p, const torch::Device& device) {
  if (p == Precision::fp16 && !device.is_cuda())
    throw DataError(
        "--precision fp16 needs --device cuda: libtorch's CPU autocast runs bfloat16 only (use bf16, or fp32)");
  if (p == Precision::bf16 && device.is_cuda()) {
    const int cc = cuda_compute_capability(device);
    if (cc > 0 && cc < 80)
      throw DataError("--precision bf16 needs a GPU of compute capability 8.0 or newer; " + device.str() + " has " +
                      std::to_string(cc / 10) + "." + std::to_string(cc % 10) + " (use fp16)");
  }
}

AutocastScope::AutocastScope(Precision p, const torch::Device& device) {
  if (p == Precision::fp32) return;
  active_ = true;
  cuda_ = device.is_cuda();
  const auto dtype = p == Precision::bf16 ? at::kBFloat16 : at::kHalf;
  if (cuda_) {
    was_enabled_ = at::autocast::is_enabled();
    was_dtype_ = at::autocast::get_autocast_gpu_dtype();
    at::autocast::set_enabled(true);
    at::autocast::set_autocast_gpu_dtype(dtype);
  } else {
    was_enabled_ = at::autocast::is_cpu_enabled();
    was_dtype_ = at::autocast::get_autocast_cpu_dtype();
    at::autocast::set_cpu_enabled(true);
    at::autocast::set_autocast_cpu_dtype(dtype);
  }
  at::autocast::increment_nesting();
}

AutocastScope::~AutocastScope() {
  if (!active_) return;
  if (at::autocast::decrement_nesting() == 0) at::autocast::clear_cache();
  if (cuda_) {
    at::autocast::set_enabled(was_enabled_);
    at::autocast::set_autocast_gpu_dtype(was_dtype_);
  } else {
    at::autocast::set_cpu_enabled(was_enabled_);
    at::autocast::set_autocast_cpu_dtype(was_dtype_);
  }
}

FullPrecision::FullPrecision() : cpu_(at::autocast::is_cpu_enabled()), cuda_(at::autocast::is_enabled()) {
  if (cpu_) at::autocast::set_cpu_enabled(false);
  if (cuda_) at::autocast::set_enabled(false);
}

FullPrecision::~FullPrecision() {
  if (cpu_) at::autocast::set_cpu_enabled(true);
  if (cuda_) at::autocast::set_enabled(true);
}

torch::Tensor as_float32(const torch::Tensor& t) {
  if (!t.defined()) return t;
  const auto s = t.scalar_type();
  return s == at::kBFloat16 || s == at::kHalf ? t.to(at::kFloat) : t;
}

}  // namespace timclr::learn
