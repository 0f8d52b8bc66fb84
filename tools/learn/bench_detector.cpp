// timclr bench detector: MYOLOv4 inference speed and memory per batch size (the job:
// liblearn/finetune/detector_bench.hpp).
#include <iomanip>
#include <iostream>
#include <sstream>

#include "libdata/core/error.hpp"
#include "liblearn/finetune/detector_bench.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

int bench_detector(int argc, char** argv) {
  learn::DetectorBenchRequest r;
  std::string batches = "1,8";
  po::options_description options("options");
  options.add_options()("size", po::value(&r.size)->default_value(416), "input side (multiple of 16)")(
      "modality", po::value(&r.modality)->default_value("rgbd"), "rgbd, rgb or depth")(
      "width", po::value(&r.width)->default_value(1.0), "channel multiplier")(
      "batch", po::value(&batches)->default_value("1,8"), "batch sizes, comma-separated")(
      "iterations", po::value(&r.iterations)->default_value(20), "timed passes per batch size")(
      "warmup", po::value(&r.warmup)->default_value(3), "untimed passes first")(
      "threads", po::value(&r.threads)->default_value(0), "libtorch threads (0 = one per core)")(
      "device", po::value(&r.device)->default_value("cpu"), "cpu or cuda")(
      "precision", po::value(&r.precision)->default_value("fp32"),
      "fp32, bf16, fp16 (CUDA) or auto (the training default of the device): the forward's autocast")(
      "fold-bn", po::value(&r.fold_bn)->default_value(true), "fold BatchNorms into convs, as eval and detect do")(
      "channels-last", po::value(&r.channels_last)->default_value("auto"),
      "channels-last weights: auto (where it pays for the batch and size, as eval and detect choose), true, false")(
      "train-step", po::bool_switch(&r.train_step),
      "time a training step instead: train mode, forward + a stand-in loss (mean squared maps) + backward, NCHW, "
      "BN unfolded (the network's cost without the YOLO loss, as benchmarks/detector_python.py --train-step)")(
      "model", po::value(&r.model),
      "time the deploy API's whole call instead (letterbox, forward, decode, NMS on 640x480 RGB-D) on this model: a "
      "run directory, a .pt export or an .onnx export (--size, --modality, --width unused)")(
      "backend", po::value(&r.backend)->default_value("auto"), "with --model: auto, torch or opencv")(
      "save-weights", po::value(&r.save_weights),
      "also write the random weights as a detector export (unfolded), e.g. for benchmarks/detector_python.py");
  auto parsed = parse(argc, argv, "timclr bench detector [--size 416] [--modality rgbd] [--batch 1,8]", options);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    r.batches.clear();
    std::stringstream list(batches);
    for (std::string item; std::getline(list, item, ',');) {
      std::size_t used = 0;
      int b = 0;
      try {
        b = std::stoi(item, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != item.size()) fail("--batch '" + batches + "': '" + item + "' is not a whole number");
      r.batches.push_back(b);
    }
    learn::run_detector_bench(r, [&](const learn::DetectorBench& bench) {
      if (bench.rows.empty()) {
        std::cout << bench.description << std::endl;
        return;
      }
      const auto& row = bench.rows.back();
      std::cout << std::fixed << std::setprecision(1) << "batch " << row.batch << ": " << row.images_per_s
                << " images/s ("
                << (!r.model.empty()    ? "API call"
                    : row.channels_last ? "channels-last"
                                        : "NCHW")
                << "), latency p50 " << row.p50_ms << " ms, p99 " << row.p99_ms << " ms per batch, peak RSS "
                << row.peak_rss_mib << " MiB" << std::endl;
    });
    return 0;
  });
}

}  // namespace timclr::cli
