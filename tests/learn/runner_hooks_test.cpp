// The hooks a job registers with the runner (Runner::add_hook): where each slot runs among the
// runner's own hooks, the schedule as a hook, and a hook's own state carried by the checkpoint
// through a kill and a --resume.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "liblearn/train/checkpoint.hpp"
#include "liblearn/train/hooks.hpp"
#include "liblearn/train/optimizer.hpp"
#include "liblearn/train/runner.hpp"
#include "support/test_support.hpp"
#include "tests/learn/learn_fixture.hpp"

namespace fs = std::filesystem;
using namespace timclr::learn;
using timclr::test::read_metrics;
using timclr::test::ScratchDir;

namespace {

// One parameter pulled towards 3 by (w - 3)^2 over 4 batches an epoch.
struct LineTask : TrainTask {
  struct Net : torch::nn::Module {
    Net() { w = register_parameter("w", torch::zeros({1})); }
    torch::Tensor w;
  };
  std::shared_ptr<Net> net = std::make_shared<Net>();
  std::int64_t batch = 0;
  torch::nn::Module& model() override { return *net; }
  std::int64_t batches_per_epoch() const override { return 4; }
  void start_epoch(std::int64_t, std::int64_t first) override { batch = first - 1; }
  bool fetch() override { return ++batch < batches_per_epoch(); }
  LossOutput loss(const StepContext&) override { return {(net->w - 3).pow(2).sum(), {}}; }
  std::int64_t batch_samples() const override { return 1; }
  std::string unit() const override { return "lines"; }
};

// Sums the losses it has seen: state that the step alone cannot give back, so only the
// checkpoint can carry it through a kill. Records the lr each step used.
struct LossSumHook : Hook {
  double sum = 0;
  bool restored_without_state = false;
  std::vector<double> lrs;
  void after_step(LoopState& s) override {
    sum += s.loss;
    lrs.push_back(s.lr);
  }
  std::string name() const override { return "loss-sum"; }
  nlohmann::json checkpoint_state() const override { return {{"sum", sum}}; }
  void restore_state(const nlohmann::json& state, std::int64_t) override {
    restored_without_state = state.is_null();
    sum = state.is_null() ? 0.0 : state.at("sum").get<double>();
  }
};

// After the checkpoint (the scored slot): reads what the checkpoint just written carries, and
// stops the run at `kill_at` as a kill -9 would (nothing after that step is written).
struct CheckpointReader : Hook {
  std::int64_t kill_at = -1;
  std::vector<double> carried;  // the loss sum in each checkpoint, as written
  void after_step(LoopState& s) override {
    if (s.step == kill_at) throw std::runtime_error("killed");
    if (!s.checkpoint) return;
    LineTask copy;
    const auto loaded = load_checkpoint(checkpoint_path(run_dir), copy.model());
    carried.push_back(loaded.meta.at("hooks").at("loss-sum").at("sum").get<double>());
  }
  fs::path run_dir;
};

RunnerConfig line_config(const fs::path& dir) {
  RunnerConfig c;
  c.run_dir = dir;
  c.quiet = true;
  c.epochs = 3;
  c.lr = 0.1;
  c.warmup_epochs = 1;
  c.checkpoint_every = 4;
  c.optimizer.kind = "sgd";
  c.optimizer.momentum = 0;
  c.optimizer.weight_decay = 0;
  return c;
}

struct Hooks {
  LossSumHook* sum;
  CheckpointReader* reader;
};

Hooks add_hooks(Runner& runner, const RunnerConfig& c, std::int64_t kill_at) {
  auto sum = std::make_unique<LossSumHook>();
  auto reader = std::make_unique<CheckpointReader>();
  Hooks h{sum.get(), reader.get()};
  reader->kill_at = kill_at;
  reader->run_dir = c.run_dir;
  runner.add_hook(std::make_unique<WarmupCosineHook>(c.lr), HookSlot::update);
  runner.add_hook(std::move(sum), HookSlot::update);
  runner.add_hook(std::move(reader), HookSlot::scored);
  return h;
}

TEST(RunnerHooks, UpdateHooksRunBeforeTheCheckpointAndScoredHooksAfterIt) {
  ScratchDir dir("hooks-order");
  LineTask task;
  const auto c = line_config(dir.path());
  Runner runner(task, c);
  const auto h = add_hooks(runner, c, -1);
  runner.run();
  // Checkpoints at steps 4, 8 and 12: each carries the sum the update hook had made by then,
  // which the scored hook reads back from the file just written.
  const auto log = read_metrics(dir.path());
  ASSERT_EQ(log.size(), 12u);
  ASSERT_EQ(h.reader->carried.size(), 3u);
  double sum = 0;
  for (std::size_t k = 0; k < log.size(); ++k) {
    sum += log[k]["loss"].get<double>();
    if ((k + 1) % 4 == 0) {
      EXPECT_DOUBLE_EQ(h.reader->carried[k / 4], sum) << "checkpoint at step " << k + 1;
    }
  }
  EXPECT_DOUBLE_EQ(h.sum->sum, sum);
  // The schedule hook set each step's lr: warm-up over the first epoch, then cosine to 0.
  ASSERT_EQ(h.sum->lrs.size(), 12u);
  for (std::int64_t k = 0; k < 12; ++k) {
    EXPECT_DOUBLE_EQ(h.sum->lrs[static_cast<std::size_t>(k)], warmup_cosine_lr(0.1, k, 4, 12)) << "step " << k + 1;
    EXPECT_DOUBLE_EQ(log[static_cast<std::size_t>(k)]["lr"].get<double>(), warmup_cosine_lr(0.1, k, 4, 12));
  }
  EXPECT_TRUE(log[0].contains("lines_per_s")) << log[0].dump() << ": the rate is in the task's unit";
}

TEST(RunnerHooks, AHooksStateComesBackFromTheCheckpointAfterAKill) {
  ScratchDir whole("hooks-whole"), killed("hooks-killed");
  LineTask a;
  const auto ca = line_config(whole.path());
  Runner ra(a, ca);
  const auto ha = add_hooks(ra, ca, -1);
  ra.run();

  LineTask b;
  auto cb = line_config(killed.path());
  {
    Runner first(b, cb);
    add_hooks(first, cb, 7);  // dies at step 7: its last checkpoint is step 4's
    EXPECT_THROW(first.run(), std::runtime_error);
  }
  LineTask resumed_task;
  cb.resume = true;
  Runner resumed(resumed_task, cb);
  const auto hb = add_hooks(resumed, cb, -1);
  resumed.run();
  EXPECT_FALSE(hb.sum->restored_without_state);
  EXPECT_EQ(hb.sum->lrs.size(), 8u) << "steps 5 to 12 ran again";
  EXPECT_EQ(hb.sum->sum, ha.sum->sum) << "the loss sum through steps 1-4 came back from the checkpoint, bit for bit";
  EXPECT_EQ(resumed_task.net->w.item<float>(), a.net->w.item<float>());
}

TEST(RunnerHooks, TwoHooksOfOneNameAreRefused) {
  ScratchDir dir("hooks-names");
  LineTask task;
  Runner runner(task, line_config(dir.path()));
  runner.add_hook(std::make_unique<LossSumHook>(), HookSlot::update);
  EXPECT_THROW(runner.add_hook(std::make_unique<LossSumHook>(), HookSlot::scored), std::logic_error);
}

}  // namespace
