// The training loop's hooks (liblearn/train/hooks.hpp), each on its own: what it writes, when,
// and what it does after a retry and at the end of a run that had already finished.
#include <gtest/gtest.h>

#include <fstream>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "liblearn/dist/group.hpp"
#include "liblearn/train/hooks.hpp"
#include "support/test_support.hpp"
#include "tests/learn/learn_fixture.hpp"

namespace fs = std::filesystem;
using namespace timclr::learn;
using timclr::test::ScratchDir;

namespace {

LoopState at_step(std::int64_t step, std::int64_t total = 10) {
  LoopState s;
  s.step = step;
  s.total = total;
  s.steps_per_epoch = 5;
  s.epoch = step > 0 ? (step - 1) / 5 : 0;
  s.loss = 1.0 / static_cast<double>(step + 1);
  s.lr = 0.01;
  s.record = {{"step", step}, {"epoch", s.epoch}, {"loss", s.loss}, {"lr", s.lr}, {"loss_a", 0.5}};
  s.terms = {"loss_a"};
  return s;
}

std::size_t lines_in(const fs::path& file) {
  std::ifstream in(file);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) n += !line.empty();
  return n;
}

}  // namespace

TEST(Hooks, MetricsKeepsOneLinePerStepAndDropsWhatARetryUndoes) {
  ScratchDir dir("hook-metrics");
  MetricsHook hook(dir.path());
  auto s = at_step(0);
  hook.before_train(s);
  for (int k = 1; k <= 4; ++k) {
    s = at_step(k);
    hook.after_step(s);
  }
  EXPECT_EQ(lines_in(dir / "metrics.jsonl"), 4u);
  EXPECT_EQ(lines_in(dir / "metrics.csv"), 5u);  // the header and 4 rows
  s = at_step(2);                                // a retry back to the checkpoint at step 2
  hook.after_restore(s);
  EXPECT_EQ(lines_in(dir / "metrics.jsonl"), 2u);
  EXPECT_EQ(lines_in(dir / "metrics.csv"), 3u);
  ASSERT_EQ(hook.records().size(), 2u);
  EXPECT_EQ(hook.records().back()["step"], 2);
}

TEST(Hooks, ProgressPrintsThePlanALinePerIntervalAndTheEnd) {
  ScratchDir dir("hook-progress");
  ProgressHook hook({"data: somewhere"}, /*quiet=*/false, /*log_every=*/1e-9, dir.path());
  testing::internal::CaptureStderr();
  auto s = at_step(2);
  hook.before_train(s);
  s = at_step(3);
  hook.after_step(s);
  hook.after_train(s);
  const auto out = testing::internal::GetCapturedStderr();
  EXPECT_NE(out.find("data: somewhere\n"), std::string::npos) << out;
  EXPECT_NE(out.find("train: 3/10 steps  epoch 1/2  loss 0.25  lr 0.01"), std::string::npos) << out;
  EXPECT_NE(out.find("train: 1 steps (3 with the 2 done before) in "), std::string::npos) << out;
  // Quiet: only the final line; a finished run: the "had finished" line instead.
  ProgressHook quiet({"data: somewhere"}, true, 1e-9, dir.path());
  testing::internal::CaptureStderr();
  s = at_step(10);
  quiet.before_train(s);
  s.finished_before = true;
  quiet.after_train(s);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  ProgressHook loud({}, false, 30, dir.path());
  testing::internal::CaptureStderr();
  loud.before_train(s);
  loud.after_train(s);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("had finished (step 10 of 10): nothing left to train"),
            std::string::npos);
}

TEST(Hooks, CheckpointSavesExactlyAtCheckpointSteps) {
  std::vector<std::int64_t> saved;
  CheckpointHook hook([&](std::int64_t at) { saved.push_back(at); });
  for (int k = 1; k <= 6; ++k) {
    auto s = at_step(k);
    s.checkpoint = k % 3 == 0;
    hook.after_step(s);
  }
  EXPECT_EQ(saved, (std::vector<std::int64_t>{3, 6}));
}

TEST(Hooks, ValidationRunsEveryNStepsAtTheEndAndOnAFinishedRunThatMissedIt) {
  ScratchDir dir("hook-validation");
  std::vector<std::int64_t> scored;
  const auto validate = [&](std::int64_t at) {
    scored.push_back(at);
    return nlohmann::json{{"AP", 0.1 * static_cast<double>(at)}};
  };
  ValidationHook hook(validate, 4, dir.path(), /*lead=*/true, nullptr, torch::kCPU);
  auto s = at_step(0);
  hook.before_train(s);
  for (int k = 1; k <= 10; ++k) {
    s = at_step(k);
    EXPECT_EQ(hook.wants_checkpoint(s), k == 4 || k == 8 || k == 10) << k;
    hook.after_step(s);
  }
  EXPECT_EQ(scored, (std::vector<std::int64_t>{4, 8, 10}));
  EXPECT_EQ(lines_in(dir / "val.jsonl"), 3u);
  // Resumed after the end: validated already, nothing runs.
  ValidationHook again(validate, 4, dir.path(), true, nullptr, torch::kCPU);
  s = at_step(10);
  again.before_train(s);
  s.finished_before = true;
  again.after_train(s);
  EXPECT_FALSE(s.validated_now);
  EXPECT_EQ(scored.size(), 3u);
  // Killed between the last checkpoint and its validation: the end is validated now.
  {
    auto lines = timclr::read_file(dir / "val.jsonl");
    lines = lines.substr(0, lines.rfind('\n', lines.size() - 2) + 1);  // drop the step-10 line
    timclr::write_file_atomic(dir / "val.jsonl", lines);
  }
  ValidationHook missed(validate, 4, dir.path(), true, nullptr, torch::kCPU);
  s = at_step(10);
  missed.before_train(s);
  s.finished_before = true;
  missed.after_train(s);
  EXPECT_TRUE(s.validated_now);
  EXPECT_EQ(scored.back(), 10);
  EXPECT_EQ(missed.records().back()["step"], 10);
}

TEST(Hooks, PlotDrawsAtCheckpointsAndAfterAFinalValidation) {
  ScratchDir dir("hook-plot");
  MetricsHook metrics(dir.path());
  PlotHook plot(dir / "loss.png", "training loss", metrics, nullptr);
  auto s = at_step(0);
  metrics.before_train(s);
  s = at_step(1);
  metrics.after_step(s);
  plot.after_step(s);  // not a checkpoint step
  EXPECT_FALSE(fs::exists(dir / "loss.png"));
  s.checkpoint = true;
  plot.after_step(s);
  ASSERT_TRUE(fs::exists(dir / "loss.png"));
  fs::remove(dir / "loss.png");
  plot.after_train(s);
  EXPECT_FALSE(fs::exists(dir / "loss.png"));
  s.validated_now = true;
  plot.after_train(s);
  EXPECT_TRUE(fs::exists(dir / "loss.png"));
}

TEST(Hooks, ReplicaCheckPassesOnOneRankAtCheckpointsOnly) {
  const auto port = timclr::test::free_port();
  timclr::learn::dist::LaunchEnv env;
  env.master_port = port;
  env.timeout = std::chrono::seconds(20);
  auto group = timclr::learn::dist::join(env, torch::kCPU);
  torch::nn::Linear model(3, 2);
  ReplicaCheckHook hook(*group, *model);
  auto s = at_step(1);
  hook.after_step(s);  // no checkpoint: no collective
  s.checkpoint = true;
  EXPECT_NO_THROW(hook.after_step(s));
}

TEST(Hooks, NonFiniteLossesAreRetriedOnceThenStopTheRun) {
  NonFinitePolicy policy(/*lead=*/false);
  EXPECT_NO_THROW(policy.retry("non-finite loss at step 3: loss nan"));
  const auto message =
      timclr::test::data_error_of([&] { policy.retry("non-finite loss at step 5: loss inf, box nan"); });
  EXPECT_NE(message.find("non-finite loss at step 5: loss inf, box nan (again after a retry from the last checkpoint)"),
            std::string::npos)
      << message;
}
