#pragma once
// The OpenCV DNN backend: an ONNX export (scripts/export-onnx) with its metadata inside
// (metadata_props "timclr"), run by cv::dnn on the CPU, or on OpenCV's CUDA target with
// --device cuda where OpenCV was built with it. No libtorch.
#include "liblearn/deploy/detector.hpp"

namespace timclr::deploy {

// The registry's entry: accepts *.onnx.
BackendEntry opencv_backend_entry();

}  // namespace timclr::deploy
