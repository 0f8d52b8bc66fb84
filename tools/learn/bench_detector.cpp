// timclr bench detector: MYOLOv4 inference speed and memory (forward, decode and NMS; random
// weights, which do not change the cost) for batch sizes given, on the chosen device.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>

#include "libdata/core/error.hpp"
#include "liblearn/core/runtime.hpp"
#include "liblearn/detect/nms.hpp"
#include "liblearn/detect/yolo_loss.hpp"
#include "liblearn/finetune/detector_run.hpp"
#include "liblearn/train/host_read.hpp"
#include "liblearn/train/job_config.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

namespace {

double peak_rss_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

}  // namespace

int bench_detector(int argc, char** argv) {
  int size = 416, iterations = 20, warmup = 3, threads = 0;
  double width = 1.0;
  bool fold_bn = true, train_step = false;
  std::string modality = "rgbd", batches = "1,8", device_name = "cpu", save, channels_last = "auto";
  po::options_description options("options");
  options.add_options()("size", po::value(&size)->default_value(416), "input side (multiple of 16)")(
      "modality", po::value(&modality)->default_value("rgbd"), "rgbd, rgb or depth")(
      "width", po::value(&width)->default_value(1.0), "channel multiplier")(
      "batch", po::value(&batches)->default_value("1,8"), "batch sizes, comma-separated")(
      "iterations", po::value(&iterations)->default_value(20), "timed passes per batch size")(
      "warmup", po::value(&warmup)->default_value(3), "untimed passes first")(
      "threads", po::value(&threads)->default_value(0), "libtorch threads (0 = one per core)")(
      "device", po::value(&device_name)->default_value("cpu"), "cpu or cuda")(
      "fold-bn", po::value(&fold_bn)->default_value(true), "fold BatchNorms into convs, as eval and detect do")(
      "channels-last", po::value(&channels_last)->default_value("auto"),
      "channels-last weights: auto (where it pays for the batch and size, as eval and detect choose), true, false")(
      "train-step", po::bool_switch(&train_step),
      "time a training step instead: train mode, forward + a stand-in loss (mean squared maps) + backward, NCHW, "
      "BN unfolded (the network's cost without the YOLO loss, as benchmarks/detector_python.py --train-step)")(
      "save-weights", po::value(&save),
      "also write the random weights as a detector export (unfolded), e.g. for benchmarks/detector_python.py");
  auto parsed = parse(argc, argv, "timclr bench detector [--size 416] [--modality rgbd] [--batch 1,8]", options);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    if (size < 32 || size % 16) fail("--size must be a multiple of 16, at least 32");
    if (iterations < 1) fail("--iterations must be at least 1");
    learn::set_threads(threads);
    const auto device = learn::select_device(device_name);
    learn::DetectorConfig config;
    config.modality = modality;
    config.width = width;
    config.anchors = {{12, 16}, {19, 36}, {40, 28}, {36, 75}, {76, 55}, {72, 146}};
    config.prior_size = size;
    learn::MYoloV4 model(config);
    model->eval();
    if (!save.empty())
      learn::write_state_dict(save, learn::detector_export(*model, size, {1}, {"person"}, learn::InputSpec()));
    model->to(device);
    if (channels_last != "auto" && channels_last != "true" && channels_last != "false")
      fail("--channels-last '" + channels_last + "': expected auto, true or false");
    if (train_step) {
      fold_bn = false;
      channels_last = "false";
      model->train();
    }
    if (fold_bn) learn::fold_batch_norms(*model);
    std::optional<torch::NoGradGuard> no_grad;
    if (!train_step) no_grad.emplace();
    std::cout << "MYOLOv4 " << modality << " width " << width << " at " << size << " px on " << device_name << ", "
              << torch::get_num_threads() << " threads, BN " << (fold_bn ? "folded" : "unfolded") << ", layout "
              << (channels_last == "auto"   ? "auto"
                  : channels_last == "true" ? "channels-last"
                                            : "NCHW")
              << ", " << iterations << " timed passes ("
              << (train_step ? "forward + stand-in loss + backward" : "forward + decode + NMS") << ")\n";
    std::stringstream list(batches);
    std::string item;
    while (std::getline(list, item, ',')) {
      const int b = std::stoi(item);
      if (b < 1) fail("--batch: sizes must be positive");
      const bool nhwc = channels_last == "true" || (channels_last == "auto" && model->channels_last_pays(b, size));
      model->set_memory_format(nhwc ? at::MemoryFormat::ChannelsLast : at::MemoryFormat::Contiguous);
      // NCHW as callers give them: forward's conversion to the model's layout is timed too.
      const auto rgb = torch::rand({b, 3, size, size}).to(device);
      const auto depth = torch::rand({b, 1, size, size}).to(device);
      std::vector<double> ms;
      for (int i = 0; i < warmup + iterations; ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        if (train_step) {
          model->zero_grad(/*set_to_none=*/true);
          const auto out = model->forward(rgb, depth);
          auto loss = (out.maps[0] * out.maps[0]).mean();
          for (int s = 1; s < learn::kDetectionScales; ++s) loss = loss + (out.maps[s] * out.maps[s]).mean();
          loss.backward();
          if (device.is_cuda()) learn::read_to_host(loss);  // the step is done when its loss is
        } else {
          const auto out = model->forward(rgb, depth);
          const auto rows = learn::decode(out, config.anchors).to(torch::kCPU);
          for (int k = 0; k < b; ++k) learn::select_detections(rows[k], learn::NmsConfig::detection());
        }
        const auto t1 = std::chrono::steady_clock::now();
        if (i >= warmup) ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      }
      std::sort(ms.begin(), ms.end());
      const auto at = [&](double q) { return ms[std::min(ms.size() - 1, static_cast<std::size_t>(q * ms.size()))]; };
      double sum = 0;
      for (double v : ms) sum += v;
      std::cout << std::fixed << std::setprecision(1) << "batch " << b << ": " << (1000.0 * b * ms.size() / sum)
                << " images/s (" << (nhwc ? "channels-last" : "NCHW") << "), latency p50 " << at(0.5) << " ms, p99 "
                << at(0.99) << " ms per batch, peak RSS " << peak_rss_mib() << " MiB\n";
    }
    return 0;
  });
}

}  // namespace timclr::cli
