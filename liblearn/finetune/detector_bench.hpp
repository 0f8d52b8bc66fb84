#pragma once
// `timclr bench detector`: MYOLOv4 inference speed and memory (forward, decode and NMS; random
// weights, which do not change the cost), or the cost of a training step (train mode, forward +
// a stand-in loss, the mean squared maps, + backward; NCHW, BN unfolded), per batch size, on one
// device. Inputs come NCHW, as callers give them: forward's conversion to the model's layout is
// timed too. The Python baseline is benchmarks/detector_python.py.
#include <functional>
#include <string>
#include <vector>

namespace timclr::learn {

struct DetectorBenchRequest {
  int size = 416;  // input side, a multiple of 16
  std::string modality = "rgbd";
  double width = 1.0;
  std::vector<int> batches = {1, 8};
  int iterations = 20, warmup = 3;  // timed passes per batch size, untimed passes first
  int threads = 0;
  std::string device = "cpu";
  bool fold_bn = true;                 // as eval and detect do
  std::string channels_last = "auto";  // auto (where it pays, as eval and detect choose), true, false
  bool train_step = false;
  std::string precision = "fp32";  // fp32, bf16, fp16 or auto: the forward pass's autocast (train/precision.hpp)
  std::string save_weights;        // also write the random weights as a detector export (unfolded)
  // With `model` (a run directory, a .pt export or an ONNX export): the deploy API's whole call,
  // Detector::detect_batch on 640 x 480 RGB-D frames (letterbox, normalisation, the backend's
  // forward, decode, NMS), through `backend` (deploy::DetectorOptions::backend). The side is the
  // model's; --size, --modality and --width are not used.
  std::string model;
  std::string backend = "auto";
};

struct DetectorBenchRow {
  int batch = 0;
  bool channels_last = false;
  double images_per_s = 0, p50_ms = 0, p99_ms = 0;  // latency per batch
  double peak_rss_mib = 0;                          // of the process, after this batch size
};

struct DetectorBench {
  std::string description;  // model, device, threads, BN, layout, what a pass is
  double open_ms = 0;       // with a model: Detector::open
  std::vector<DetectorBenchRow> rows;
};

// DataError for a size that is not a multiple of 16 (or below 32), fewer than one iteration, a
// batch size below 1, an unknown --channels-last or device. `on_row` is called once before the
// first batch size (no rows yet: the description) and after each (progress on a slow device).
DetectorBench run_detector_bench(const DetectorBenchRequest& request,
                                 const std::function<void(const DetectorBench&)>& on_row = {});

}  // namespace timclr::learn
