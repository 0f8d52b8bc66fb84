#pragma once
// The libtorch backend of the deploy API (liblearn/deploy/detector.hpp): a finetune run
// directory (its EMA weights, as `eval` and `detect` use them) or a `finetune export` file
// (detector.pt), loaded for inference: BatchNorms folded into their convs on the device and, on
// CPU, channels-last weights where they pay at batch 1 and the model's side
// (MYoloV4Impl::channels_last_pays). The header has no libtorch in it.
namespace timclr::learn {

// Adds the libtorch entries to deploy's backend table: "torch" (a folder with config.json, or a
// .pt file) and "torchscript" (a .torchscript file, torchscript_backend.hpp). Idempotent;
// timclr's tools call it at start.
void register_torch_backend();

}  // namespace timclr::learn
