// Mixed precision and dynamic loss scaling (liblearn/train/precision.hpp, loss_scaler.hpp):
// GradScaler's rules on the CPU path, a step with an overflowing gradient skipped through the
// real runner, loss scaling that changes nothing when nothing overflows, bf16 autocast within a
// stated tolerance of fp32, and what a user is told when a precision does not fit the device.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "learn/learn_fixture.hpp"
#include "libdata/core/files.hpp"
#include "liblearn/pretrain/pretrain_job.hpp"
#include "liblearn/train/hooks.hpp"
#include "liblearn/train/job_config.hpp"
#include "liblearn/train/loss_scaler.hpp"
#include "liblearn/train/precision.hpp"
#include "liblearn/train/runner.hpp"
#include "support/test_support.hpp"

namespace timclr::learn {
namespace {

namespace fs = std::filesystem;
using test::data_error_of;
using test::read_metrics;
using test::run_timclr;
using test::ScratchDir;

LossScaler scaler_with(std::int64_t interval, double init = 65536.0) {
  LossScaleConfig c;
  c.enabled = true;
  c.growth_interval = interval;
  c.init_scale = init;
  return LossScaler(c, torch::kCPU);
}

float scale_of(const LossScaler& s) { return s.current().item<float>(); }

TEST(LossScaler, FollowsGradScalersRules) {
  auto s = scaler_with(3);
  const auto clean = torch::zeros({1}), inf = torch::ones({1});
  EXPECT_EQ(scale_of(s), 65536.0f);
  s.update(clean);
  s.update(clean);
  EXPECT_EQ(scale_of(s), 65536.0f) << "grew before 3 clean steps";
  s.update(clean);
  EXPECT_EQ(scale_of(s), 131072.0f) << "3 clean steps in a row double the scale";
  s.update(clean);
  s.update(inf);
  EXPECT_EQ(scale_of(s), 65536.0f) << "an overflow halves it";
  s.update(clean);
  s.update(clean);
  EXPECT_EQ(scale_of(s), 65536.0f) << "the overflow restarted the count of clean steps";
  s.update(clean);
  EXPECT_EQ(scale_of(s), 131072.0f);
  // Growth that would overflow float32 is not taken (the counter still restarts).
  auto top = scaler_with(1, std::ldexp(1.0, 127));
  top.update(clean);
  EXPECT_EQ(scale_of(top), std::ldexp(1.0f, 127));
  EXPECT_TRUE(std::isfinite(scale_of(top)));
}

TEST(LossScaler, UnscalesExactlyAndFindsInfAndNaN) {
  auto s = scaler_with(2000);
  auto g1 = torch::tensor({1.5f, -3.25f, 1e-30f}) * 65536.0f, g2 = torch::tensor({7.0f}) * 65536.0f;
  auto found = s.unscale({g1, g2, torch::Tensor()});
  EXPECT_EQ(found.item<float>(), 0.0f);
  EXPECT_TRUE(torch::equal(g1, torch::tensor({1.5f, -3.25f, 1e-30f})));
  EXPECT_TRUE(torch::equal(g2, torch::tensor({7.0f})));
  for (const float bad : {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::quiet_NaN()}) {
    auto g = torch::tensor({1.0f, bad});
    EXPECT_EQ(s.unscale({torch::ones({2}), g}).item<float>(), 1.0f) << bad;
  }
  // Its state is what the checkpoint holds, and comes back.
  s.update(torch::ones({1}));
  auto restored = scaler_with(2000);
  restored.load_state(s.state());
  EXPECT_EQ(scale_of(restored), 32768.0f);
  EXPECT_NE(data_error_of([&] {
              restored.load_state({{"amp/scale", torch::ones({1})}});
            }).find("incomplete"),
            std::string::npos);
  // Disabled: the loss and the gradients are left as they are, and there is no state.
  LossScaler off(LossScaleConfig{}, torch::kCPU);
  const auto loss = torch::tensor(2.0f);
  EXPECT_TRUE(off.scale(loss).is_same(loss));
  EXPECT_TRUE(off.state().empty());
}

// A one-parameter task whose third batch overflows the scaled gradient while its loss stays
// finite (x = 1e36: loss 1e36 w, scaled by 65536 past float32's 3.4e38).
struct OverflowTask : TrainTask {
  struct Net : torch::nn::Module {
    Net() { w = register_parameter("w", torch::ones({1})); }
    torch::Tensor w;
  };
  std::shared_ptr<Net> net = std::make_shared<Net>();
  std::int64_t batch = 0;
  std::vector<double> xs{1, 2, 1e36, 3, 4, 5};
  torch::nn::Module& model() override { return *net; }
  std::int64_t batches_per_epoch() const override { return static_cast<std::int64_t>(xs.size()); }
  void start_epoch(std::int64_t, std::int64_t first) override { batch = first - 1; }
  bool fetch() override { return ++batch < batches_per_epoch(); }
  LossOutput loss(const StepContext&) override {
    return {(net->w * static_cast<float>(xs[static_cast<std::size_t>(batch)])).sum(), {}};
  }
  std::int64_t batch_samples() const override { return 1; }
  int after_steps = 0;
  void after_step(const StepContext&) override { ++after_steps; }
};

TEST(LossScaler, AnOverflowingGradientSkipsExactlyOneStepAndHalvesTheScale) {
  ScratchDir dir("amp-skip");
  OverflowTask task;
  RunnerConfig c;
  c.run_dir = dir.path();
  c.quiet = true;
  c.lr = 0.01;
  c.optimizer.kind = "sgd";
  c.optimizer.momentum = 0;
  c.optimizer.weight_decay = 0;
  c.loss_scale.enabled = true;
  Runner runner(task, c);
  runner.add_hook(std::make_unique<WarmupCosineHook>(c.lr), HookSlot::update);
  const auto summary = runner.run();
  EXPECT_EQ(summary.steps, 6);
  EXPECT_EQ(summary.skipped_steps, 1);
  EXPECT_EQ(task.after_steps, 5) << "a skipped step has no after_step (no EMA or momentum update)";
  const auto log = read_metrics(dir.path());
  ASSERT_EQ(log.size(), 6u);
  for (std::size_t i = 0; i < log.size(); ++i) {
    EXPECT_EQ(log[i]["skipped"].get<int>(), i == 2 ? 1 : 0) << "step " << i + 1;
    EXPECT_EQ(log[i]["loss_scale"].get<double>(), i < 2 ? 65536.0 : 32768.0) << "step " << i + 1;
    EXPECT_TRUE(std::isfinite(log[i]["loss"].get<double>()));
  }
  // w moved by every step but the skipped one: w = 1 - Σ lr_t x_t over the others (the
  // warm-up-free cosine of 6 steps), each unscaled gradient exactly x_t.
  double want = 1.0;
  for (std::int64_t t = 0; t < 6; ++t)
    if (t != 2)
      want = static_cast<float>(want - static_cast<float>(warmup_cosine_lr(c.lr, t, 0, 6)) *
                                           static_cast<float>(task.xs[static_cast<std::size_t>(t)]));
  EXPECT_NEAR(task.net->w.item<float>(), want, 1e-6);
  const auto optim = test::checkpoint_tensors(checkpoint_path(dir.path()), "optim");
  ASSERT_TRUE(optim.count("amp/scale"));
  EXPECT_EQ(optim.at("amp/scale").item<float>(), 32768.0f);
}

std::map<std::string, std::string> twenty_steps(const std::map<std::string, std::string>& more = {}) {
  std::map<std::string, std::string> o = {{"--max-steps", "20"}, {"--epochs", "100"}};
  for (const auto& [k, v] : more) o[k] = v;
  return o;
}

// 20 steps of the tiny TimCLR as it is (DIR/plain) and with `more` flags (DIR/other): their
// metrics, or two empty lists (and a failure) when a run failed or logged another count.
using Metrics = std::vector<nlohmann::json>;
std::pair<Metrics, Metrics> plain_and_other(const ScratchDir& dir, const std::map<std::string, std::string>& more) {
  const auto plain = run_timclr(test::tiny_pretrain(dir / "plain", twenty_steps()));
  const auto other = run_timclr(test::tiny_pretrain(dir / "other", twenty_steps(more)));
  EXPECT_EQ(plain.status, 0) << plain.output;
  EXPECT_EQ(other.status, 0) << other.output;
  auto a = read_metrics(dir / "plain"), b = read_metrics(dir / "other");
  EXPECT_EQ(a.size(), 20u);
  EXPECT_EQ(b.size(), 20u);
  if (a.size() != 20u || b.size() != 20u) return {};
  return {a, b};
}

TEST(Precision, LossScalingWithoutOverflowChangesNoNumber) {
  // The scale is a power of two: scaling the loss and unscaling the gradients is exact in fp32.
  ScratchDir dir("amp-exact");
  const auto [a, b] = plain_and_other(dir, {{"--loss-scale", "dynamic"}});
  ASSERT_FALSE(a.empty());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i]["loss"].get<double>(), b[i]["loss"].get<double>()) << "step " << i + 1;
    EXPECT_EQ(a[i]["grad_norm"].get<double>(), b[i]["grad_norm"].get<double>()) << "step " << i + 1;
    EXPECT_FALSE(a[i].contains("loss_scale"));
    EXPECT_EQ(b[i]["skipped"].get<int>(), 0);
  }
  const auto config = read_json(dir / "other" / "config.json");
  EXPECT_EQ(config["precision"], "fp32") << "auto on a CPU is fp32";
  EXPECT_EQ(config["loss-scale"], "dynamic");
  EXPECT_EQ(read_json(dir / "plain" / "config.json")["loss-scale"], "off") << "auto without fp16 is off";
}

// The stated tolerance of bf16 autocast on a CPU, from 20 steps of the tiny TimCLR (measured:
// step 1, same weights, 0.4 % apart; later steps, whose weights have drifted apart, up to 3.2 %,
// mean 1.2 %): step 1 within 1 %, every step within 6 %, the mean loss of the 20 within 2 %.
TEST(Precision, Bf16AutocastTrainsWithinTheStatedToleranceOfFp32) {
  ScratchDir dir("amp-bf16");
  const auto [a, b] = plain_and_other(dir, {{"--precision", "bf16"}});
  ASSERT_FALSE(a.empty());
  double sum_a = 0, sum_b = 0;
  bool differs = false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double la = a[i]["loss"].get<double>(), lb = b[i]["loss"].get<double>();
    EXPECT_LT(std::abs(la - lb) / la, i == 0 ? 0.01 : 0.06) << "step " << i + 1 << ": " << la << " vs " << lb;
    sum_a += la;
    sum_b += lb;
    differs = differs || la != lb;
  }
  EXPECT_LT(std::abs(sum_a - sum_b) / sum_a, 0.02);
  EXPECT_TRUE(differs) << "bf16 gave fp32's losses to the last bit: autocast did not run";
  EXPECT_EQ(read_json(dir / "other" / "config.json")["precision"], "bf16");
}

// --channels-last true (auto's choice on CUDA) trains the encoders in NHWC: the first two losses
// match NCHW's to float rounding, and are not the same bits (the layout did change).
TEST(Precision, ChannelsLastPretrainsTheSameNetwork) {
  ScratchDir dir("pretrain-nhwc");
  const std::map<std::string, std::string> two = {{"--max-steps", "2"}, {"--epochs", "100"}};
  auto nhwc = two;
  nhwc["--channels-last"] = "true";
  ASSERT_EQ(run_timclr(test::tiny_pretrain(dir / "nchw", two)).status, 0);
  const auto res = run_timclr(test::tiny_pretrain(dir / "nhwc", nhwc));
  ASSERT_EQ(res.status, 0) << res.output;
  const auto a = read_metrics(dir / "nchw"), b = read_metrics(dir / "nhwc");
  ASSERT_EQ(a.size(), 2u);
  ASSERT_EQ(b.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i)
    EXPECT_NEAR(a[i]["loss"].get<double>(), b[i]["loss"].get<double>(), 1e-5 * a[i]["loss"].get<double>())
        << "step " << i + 1;
  EXPECT_TRUE(a[0]["loss"] != b[0]["loss"] || a[1]["loss"] != b[1]["loss"])
      << "NHWC gave NCHW's losses to the last bit: the layout did not change";
  for (const auto& [name, t] : test::checkpoint_model(dir / "nhwc" / "checkpoint.pt"))
    EXPECT_TRUE(t.is_contiguous()) << name;
}

TEST(Precision, APrecisionTheDeviceCannotRunIsAClearError) {
  ScratchDir dir("amp-refused");
  const auto fp16 = run_timclr(test::tiny_pretrain(dir / "run", twenty_steps({{"--precision", "fp16"}})));
  EXPECT_NE(fp16.status, 0);
  EXPECT_NE(fp16.output.find("--precision fp16 needs --device cuda"), std::string::npos) << fp16.output;
  const auto bad = run_timclr(test::tiny_pretrain(dir / "run2", twenty_steps({{"--precision", "fp8"}})));
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find("precision"), std::string::npos) << bad.output;
  EXPECT_EQ(precision_name(default_precision(torch::kCPU)), "fp32");
  EXPECT_NE(data_error_of([] { parse_precision("auto"); }).find("auto"), std::string::npos);
  // A run recorded before --precision existed resumes as fp32 without loss scaling.
  const auto before = resume_defaults({&pretrain_options()});
  EXPECT_EQ(before.at("precision"), "fp32");
  EXPECT_EQ(before.at("loss-scale"), "off");
}

TEST(Precision, AutocastScopesNestAndTheLossesRunInFloat32) {
  const auto x = torch::randn({4, 8}), w = torch::randn({8, 8});
  {
    const AutocastScope outer(Precision::bf16, torch::kCPU);
    EXPECT_EQ(torch::mm(x, w).scalar_type(), torch::kBFloat16);
    {
      const FullPrecision fp32;
      EXPECT_EQ(torch::mm(x, w).scalar_type(), torch::kFloat);
    }
    EXPECT_EQ(torch::mm(x, w).scalar_type(), torch::kBFloat16) << "FullPrecision did not restore autocast";
    {
      const AutocastScope none(Precision::fp32, torch::kCPU);
      EXPECT_EQ(torch::mm(x, w).scalar_type(), torch::kBFloat16) << "fp32 is no scope at all";
    }
  }
  EXPECT_EQ(torch::mm(x, w).scalar_type(), torch::kFloat) << "autocast outlived its scope";
  EXPECT_EQ(as_float32(x.to(torch::kBFloat16)).scalar_type(), torch::kFloat);
  EXPECT_TRUE(as_float32(x).is_same(x));
}

}  // namespace
}  // namespace timclr::learn
