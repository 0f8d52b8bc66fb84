#pragma once
// The deploy API's `torchscript` backend: a frozen TorchScript graph written by
// scripts/export-torchscript (detector.torchscript), run by libtorch's JIT. With --optimize
// mkldnn the graph's convs are oneDNN's with prepacked weights and fused activations, which at
// small inputs (128 px, batch 1) is several times faster than the eager `torch` backend (the
// README's deploy table). The export's metadata is the archive's extra file `timclr.json`.
// CPU only is tested (an mkldnn-optimised graph runs on CPU only).
#include "liblearn/deploy/detector.hpp"

namespace timclr::learn {

// The registry's entry (register_torch_backend adds it): accepts *.torchscript.
deploy::BackendEntry torchscript_backend_entry();

}  // namespace timclr::learn
