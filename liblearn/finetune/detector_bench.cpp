#include "liblearn/finetune/detector_bench.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <iomanip>
#include <optional>
#include <sstream>

#include <opencv2/core.hpp>

#include "libdata/core/error.hpp"
#include "liblearn/core/runtime.hpp"
#include "liblearn/deploy/detector.hpp"
#include "liblearn/detect/nms.hpp"
#include "liblearn/detect/yolo_loss.hpp"
#include "liblearn/finetune/detector_run.hpp"
#include "liblearn/finetune/torch_backend.hpp"
#include "liblearn/train/host_read.hpp"
#include "liblearn/train/job_config.hpp"
#include "liblearn/train/precision.hpp"

namespace timclr::learn {

namespace {

double peak_rss_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

// The rows' numbers from one batch size's timed passes (ms per pass).
DetectorBenchRow bench_row(int batch, bool channels_last, std::vector<double> ms) {
  std::sort(ms.begin(), ms.end());
  const auto at = [&](double q) { return ms[std::min(ms.size() - 1, static_cast<std::size_t>(q * ms.size()))]; };
  double sum = 0;
  for (double v : ms) sum += v;
  return {batch, channels_last, 1000.0 * batch * ms.size() / sum, at(0.5), at(0.99), peak_rss_mib()};
}

// The deploy API's call on a model file, as a robot program makes it.
DetectorBench run_deploy_bench(const DetectorBenchRequest& r, const std::function<void(const DetectorBench&)>& on_row) {
  register_torch_backend();
  deploy::DetectorOptions options;
  options.backend = r.backend;
  options.device = r.device;
  options.threads = r.threads;
  const auto t0 = std::chrono::steady_clock::now();
  auto detector = deploy::Detector::open(r.model, options);
  DetectorBench bench;
  bench.open_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const auto& m = detector.metadata();
  std::ostringstream d;
  d << "deploy::Detector on " << r.model << ": " << m.modality << " at " << m.size << " px, " << detector.backend()
    << " backend on " << r.device << ", " << detector.threads() << " threads, open " << std::fixed
    << std::setprecision(0) << bench.open_ms << " ms, " << r.iterations
    << " timed calls (640x480 RGB-D in: letterbox + forward + decode + NMS)";
  bench.description = d.str();
  if (on_row) on_row(bench);
  cv::Mat bgr(480, 640, CV_8UC3), depth(480, 640, CV_16UC1);
  cv::randu(bgr, 0, 256);
  cv::randu(depth, 0, 8000);
  for (const int b : r.batches) {
    const std::vector<cv::Mat> rgb_batch(static_cast<std::size_t>(b), bgr),
        depth_batch(static_cast<std::size_t>(b), depth);
    std::vector<double> ms;
    for (int i = 0; i < r.warmup + r.iterations; ++i) {
      const auto start = std::chrono::steady_clock::now();
      detector.detect_batch(rgb_batch, depth_batch);
      const auto end = std::chrono::steady_clock::now();
      if (i >= r.warmup) ms.push_back(std::chrono::duration<double, std::milli>(end - start).count());
    }
    bench.rows.push_back(bench_row(b, false, ms));
    if (on_row) on_row(bench);
  }
  return bench;
}

}  // namespace

DetectorBench run_detector_bench(const DetectorBenchRequest& r,
                                 const std::function<void(const DetectorBench&)>& on_row) {
  if (r.iterations < 1) fail("--iterations must be at least 1");
  for (const int b : r.batches)
    if (b < 1) fail("--batch: sizes must be positive");
  if (!r.model.empty()) return run_deploy_bench(r, on_row);
  if (r.size < 32 || r.size % 16) fail("--size must be a multiple of 16, at least 32");
  if (r.channels_last != "auto" && r.channels_last != "true" && r.channels_last != "false")
    fail("--channels-last '" + r.channels_last + "': expected auto, true or false");
  set_threads(r.threads);
  const auto device = select_device(r.device);
  const Precision precision = r.precision == "auto" ? default_precision(device) : parse_precision(r.precision);
  check_precision(precision, device);
  DetectorConfig config;
  config.modality = r.modality;
  config.width = r.width;
  config.anchors = {{12, 16}, {19, 36}, {40, 28}, {36, 75}, {76, 55}, {72, 146}};
  config.prior_size = r.size;
  MYoloV4 model(config);
  model->eval();
  if (!r.save_weights.empty())
    write_state_dict(r.save_weights, detector_export(*model, r.size, {1}, {"person"}, InputSpec()));
  model->to(device);
  const bool fold_bn = r.fold_bn && !r.train_step;
  const std::string layout = r.train_step ? "false" : r.channels_last;
  if (r.train_step) model->train();
  if (fold_bn) fold_batch_norms(*model);
  std::optional<torch::NoGradGuard> no_grad;
  if (!r.train_step) no_grad.emplace();
  DetectorBench bench;
  std::ostringstream d;
  d << "MYOLOv4 " << r.modality << " width " << r.width << " at " << r.size << " px on " << r.device << ", "
    << torch::get_num_threads() << " threads, BN " << (fold_bn ? "folded" : "unfolded") << ", layout "
    << (layout == "auto"   ? "auto"
        : layout == "true" ? "channels-last"
                           : "NCHW")
    << ", precision " << precision_name(precision) << ", " << r.iterations << " timed passes ("
    << (r.train_step ? "forward + stand-in loss + backward" : "forward + decode + NMS") << ")";
  bench.description = d.str();
  if (on_row) on_row(bench);  // no row yet: the description
  for (const int b : r.batches) {
    const bool nhwc = layout == "true" || (layout == "auto" && model->channels_last_pays(b, r.size));
    model->set_memory_format(nhwc ? at::MemoryFormat::ChannelsLast : at::MemoryFormat::Contiguous);
    const auto rgb = torch::rand({b, 3, r.size, r.size}).to(device);
    const auto depth = torch::rand({b, 1, r.size, r.size}).to(device);
    std::vector<double> ms;
    for (int i = 0; i < r.warmup + r.iterations; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      if (r.train_step) {
        model->zero_grad(/*set_to_none=*/true);
        DetectorOutput out;
        {
          const AutocastScope autocast(precision, device);
          out = model->forward(rgb, depth);
        }
        for (auto& m : out.maps) m = as_float32(m);
        auto loss = (out.maps[0] * out.maps[0]).mean();
        for (int s = 1; s < kDetectionScales; ++s) loss = loss + (out.maps[s] * out.maps[s]).mean();
        loss.backward();
        if (device.is_cuda()) read_to_host(loss);  // the step is done when its loss is
      } else {
        DetectorOutput out;
        {
          const AutocastScope autocast(precision, device);
          out = model->forward(rgb, depth);
        }
        for (auto& m : out.maps) m = as_float32(m);
        const auto rows = decode(out, config.anchors).to(torch::kCPU);
        for (int k = 0; k < b; ++k) select_detections(rows[k], NmsConfig::detection());
      }
      const auto t1 = std::chrono::steady_clock::now();
      if (i >= r.warmup) ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    }
    bench.rows.push_back(bench_row(b, nhwc, std::move(ms)));
    if (on_row) on_row(bench);
  }
  return bench;
}

}  // namespace timclr::learn
