// One TimCLR training step (both views through the query encoder + predictors, the momentum
// encoder, L_MCL, backward, LARS, momentum update) on random tensors: needs only libtorch and
// liblearn's model code, so it builds wherever a libtorch exists (cmake -DTIMCLR_MODEL_ONLY=ON).
//   bench_pretrain_step [--size 224] [--batch 32] [--steps 10] [--warmup 2] [--width 1]
//                       [--device cpu|cuda] [--threads N] [--learner timclr] [--precision fp32|bf16|fp16]
// --precision: the forward pass under the runner's autocast (train/precision.hpp), and with fp16
// the runner's dynamic loss scaling (scale, unscale, update), as `timclr pretrain` runs them.
// Prints steps/s and pairs/s (a pair = two RGB-D views). Compare with pretrain_step.py.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>

#include <torch/torch.h>

#include "liblearn/learners/learner.hpp"
#include "liblearn/train/loss_scaler.hpp"
#include "liblearn/train/optimizer.hpp"
#include "liblearn/train/precision.hpp"

using namespace timclr::learn;

int main(int argc, char** argv) {
  int size = 224, batch = 32, steps = 10, warmup = 2, threads = 0;
  double width = 1.0;
  std::string device_name = "cpu", learner_name = "timclr", unimodal_at = "fusion", precision_name = "fp32";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--size")
      size = std::stoi(v);
    else if (a == "--batch")
      batch = std::stoi(v);
    else if (a == "--steps")
      steps = std::stoi(v);
    else if (a == "--warmup")
      warmup = std::stoi(v);
    else if (a == "--width")
      width = std::stod(v);
    else if (a == "--threads")
      threads = std::stoi(v);
    else if (a == "--device")
      device_name = v;
    else if (a == "--learner")
      learner_name = v;
    else if (a == "--unimodal-at")
      unimodal_at = v;
    else if (a == "--precision")
      precision_name = v;
    else {
      std::fprintf(stderr, "bench_pretrain_step: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  if (threads > 0) torch::set_num_threads(threads);
  const torch::Device device = device_name == "cuda" ? torch::kCUDA : torch::kCPU;
  const Precision precision = parse_precision(precision_name);
  check_precision(precision, device);
  LossScaleConfig scaling;
  scaling.enabled = precision == Precision::fp16;
  LossScaler scaler(scaling, device);
  torch::manual_seed(0);
  const auto& info = find_learner(learner_name);
  nlohmann::json options = {{"width", width}};
  if (learner_name == "timclr") options["unimodal-at"] = unimodal_at;
  auto learner = info.make(resolve_options(info, options));
  learner->to(device);
  learner->train();
  std::vector<std::pair<std::string, torch::Tensor>> params;
  for (const auto& p : learner->named_parameters(true))
    if (p.value().requires_grad()) params.emplace_back(p.key(), p.value());
  Optimizer opt(params, OptimizerConfig{});
  PairBatch b;
  for (int v = 0; v < 2; ++v) {
    b.rgb[v] = torch::randn({batch, 3, size, size}, torch::TensorOptions().device(device));
    b.depth[v] = torch::rand({batch, 1, size, size}, torch::TensorOptions().device(device));
  }
  const auto sync = [&] {
    if (device.is_cuda()) torch::cuda::synchronize();
  };
  double seconds = 0;
  for (int s = 0; s < warmup + steps; ++s) {
    sync();
    const auto t0 = std::chrono::steady_clock::now();
    LossOutput out;
    {
      const AutocastScope autocast(precision, device);
      out = learner->loss(b, {s, warmup + steps});
    }
    scaler.scale(out.loss).backward();
    if (scaler.enabled()) {
      std::vector<torch::Tensor> grads;
      for (const auto& [_, p] : params) grads.push_back(p.grad());
      scaler.update(scaler.unscale(grads));
    }
    opt.step(0.01);
    opt.zero_grad();
    learner->after_step({s, warmup + steps});
    sync();
    if (s >= warmup) seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  std::printf(
      "bench_pretrain_step %s size %d batch %d width %g device %s precision %s threads %d: %.3f s/step, %.2f pairs/s\n",
      learner_name.c_str(), size, batch, width, device_name.c_str(), precision_name.c_str(), at::get_num_threads(),
      seconds / steps, batch * steps / seconds);
  return 0;
}
