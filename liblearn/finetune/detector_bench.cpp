#include "liblearn/finetune/detector_bench.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <optional>
#include <sstream>

#include "libdata/core/error.hpp"
#include "liblearn/core/runtime.hpp"
#include "liblearn/detect/nms.hpp"
#include "liblearn/detect/yolo_loss.hpp"
#include "liblearn/finetune/detector_run.hpp"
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

}  // namespace

DetectorBench run_detector_bench(const DetectorBenchRequest& r,
                                 const std::function<void(const DetectorBench&)>& on_row) {
  if (r.size < 32 || r.size % 16) fail("--size must be a multiple of 16, at least 32");
  if (r.iterations < 1) fail("--iterations must be at least 1");
  if (r.channels_last != "auto" && r.channels_last != "true" && r.channels_last != "false")
    fail("--channels-last '" + r.channels_last + "': expected auto, true or false");
  for (const int b : r.batches)
    if (b < 1) fail("--batch: sizes must be positive");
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
    std::sort(ms.begin(), ms.end());
    const auto at = [&](double q) { return ms[std::min(ms.size() - 1, static_cast<std::size_t>(q * ms.size()))]; };
    double sum = 0;
    for (double v : ms) sum += v;
    bench.rows.push_back({b, nhwc, 1000.0 * b * ms.size() / sum, at(0.5), at(0.99), peak_rss_mib()});
    if (on_row) on_row(bench);
  }
  return bench;
}

}  // namespace timclr::learn
