#pragma once
// The memory layout of a module's 4-D weights and buffers (convolutions): channels-last (NHWC)
// lets oneDNN's CPU convolutions and cuDNN's tensor-core kernels skip their layout reorders.
// One conversion for every model: the learners' (pretrain --channels-last) and the detector's
// (MYoloV4Impl::set_memory_format, which also converts its inputs).
#include <torch/torch.h>

namespace timclr::learn {

// Every 4-D parameter and buffer of `module` made contiguous in `format`, in place (set_data:
// the optimiser's references stay valid). Other tensors are left as they are.
void set_weights_memory_format(torch::nn::Module& module, at::MemoryFormat format);

}  // namespace timclr::learn
