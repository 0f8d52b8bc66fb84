// The real `timclr pretrain` runner on a small synthetic cache: MoCo's momentum algebra across
// checkpoints, exact resume after kill -9, export read by Python, and bad input.
#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <fstream>
#include <thread>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "learn/learn_fixture.hpp"
#include "libdata/core/files.hpp"
#include "liblearn/io/state_dict.hpp"
#include "support/test_support.hpp"

namespace timclr::learn {
namespace {

namespace fs = std::filesystem;
using test::learn_pair_cache;
using test::run_command;
using test::run_timclr;
using test::ScratchDir;

using test::checkpoint_model;

std::string tiny(const fs::path& out, const std::map<std::string, std::string>& overrides = {}) {
  return test::tiny_pretrain(out, overrides);
}

std::vector<nlohmann::json> metrics(const fs::path& run) { return test::read_metrics(run); }

TEST(PretrainRunner, RunsMoCoMomentumAlgebraAcrossCheckpoints) {
  ScratchDir dir("pretrain-moco");
  const auto run = dir / "run";
  const double m = 0.9;
  const auto res = run_timclr(tiny(
      run, {{"--max-steps", "3"}, {"--checkpoint-every", "1"}, {"--keep-checkpoints", "-"}, {"--momentum", "0.9"}}));
  ASSERT_EQ(res.status, 0) << res.output;
  std::map<std::string, torch::Tensor> ck[4];
  for (int s = 0; s <= 3; ++s) {
    char name[32];
    std::snprintf(name, sizeof name, "step-%07d.pt", s);
    ck[s] = checkpoint_model(run / "checkpoints" / name);
  }
  int params = 0;
  for (const auto& [name, t] : ck[0]) {
    ASSERT_EQ(name.find("key_predictor"), std::string::npos) << "the key side has a predictor: " << name;
    if (name.rfind("key_", 0) != 0) continue;
    const auto qname = name.substr(4);  // key_encoder.* <-> encoder.*, key_projector_* <-> projector_*
    ASSERT_TRUE(ck[0].count(qname)) << qname;
    EXPECT_TRUE(torch::equal(t, ck[0][qname])) << "θ_k(0) != θ_q(0) for " << name;
    const bool buffer = name.find("running_") != std::string::npos || name.find("num_batches") != std::string::npos;
    if (buffer) continue;
    ++params;
    for (int s = 0; s < 3; ++s) {
      // θ_k(t+1) = m θ_k(t) + (1 − m) θ_q(t+1), computed as the learner does (float32, in place).
      const auto want = ck[s][name].clone().mul_(m).add_(ck[s + 1][qname], 1.0 - m);
      EXPECT_TRUE(torch::equal(ck[s + 1][name], want)) << name << " at step " << s + 1;
    }
  }
  EXPECT_GT(params, 50);
  // The key encoder runs in training mode: its BN running statistics move on their own.
  const auto key_mean = ck[3]["key_encoder.rgb.bn1.running_mean"];
  EXPECT_FALSE(torch::equal(key_mean, ck[0]["key_encoder.rgb.bn1.running_mean"]));
  EXPECT_FALSE(torch::equal(key_mean, ck[3]["encoder.rgb.bn1.running_mean"]));
  // Every record names its loss terms, lr, m, grad norm and rates.
  const auto log = metrics(run);
  ASSERT_EQ(log.size(), 3u);
  for (const char* key :
       {"loss", "loss_rgbd", "loss_rgb_d", "loss_d_rgb", "lr", "m", "grad_norm", "pairs_per_s", "data_wait"})
    EXPECT_TRUE(log[0].contains(key)) << key;
  EXPECT_TRUE(fs::exists(run / "loss.png"));
  EXPECT_TRUE(fs::exists(run / "config.json"));
}

// Runs `opts` straight, and again killed with -9 once it has logged 7 of its 12 steps (its
// checkpoint at 6) and resumed; every record's `keys` must be equal to the last bit.
void expect_kill9_resume_bit_for_bit(const std::string& tag, std::map<std::string, std::string> opts,
                                     const std::vector<std::string>& keys) {
  ScratchDir dir(tag);
  const auto straight = dir / "straight", killed = dir / "killed";
  opts["--max-steps"] = "12";
  opts["--checkpoint-every"] = "3";
  auto resume = opts;
  resume["--resume"] = "-";
  ASSERT_EQ(run_timclr(tiny(straight, opts)).status, 0);
  const std::string cmd =
      std::string(TIMCLR_BINARY) + " " + tiny(killed, opts) + " > " + (dir / "log").string() + " 2>&1 & echo $!";
  const auto started = run_command(cmd);
  const int pid = std::stoi(started.output);
  for (int i = 0; i < 600 && metrics(killed).size() < 7; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ::kill(pid, SIGKILL);
  run_command("while kill -0 " + std::to_string(pid) + " 2>/dev/null; do sleep 0.05; done");
  const auto logged = metrics(killed).size();
  ASSERT_GE(logged, 7u);
  ASSERT_LT(logged, 12u) << "the run finished before it was killed";
  const auto resumed = run_timclr(tiny(killed, resume));
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  const auto a = metrics(straight), b = metrics(killed);
  ASSERT_EQ(a.size(), 12u);
  ASSERT_EQ(b.size(), 12u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i]["step"], b[i]["step"]);
    for (const auto& key : keys) {
      ASSERT_TRUE(a[i].contains(key)) << key;
      EXPECT_EQ(a[i][key].get<double>(), b[i][key].get<double>()) << key << " at step " << i + 1;
    }
  }
}

TEST(PretrainRunner, ResumeAfterKill9ReproducesTheLossesBitForBit) {
  expect_kill9_resume_bit_for_bit("pretrain-resume", {}, {"loss", "grad_norm"});
}

// bf16 autocast with dynamic loss scaling that grows every 2 steps: the scale and its counter
// come back from the checkpoint (a resume that restarted them would log another loss_scale).
TEST(PretrainRunner, ResumeWithLossScalingReproducesTheLossesAndTheScale) {
  expect_kill9_resume_bit_for_bit(
      "pretrain-resume-amp",
      {{"--precision", "bf16"}, {"--loss-scale", "dynamic"}, {"--loss-scale-growth-interval", "2"}},
      {"loss", "grad_norm", "loss_scale", "skipped"});
}

TEST(PretrainRunner, ExportLoadsInPythonAndIntoTorchvision) {
  ASSERT_FALSE(test::torch_python().empty());
  ScratchDir dir("pretrain-export");
  const auto run = dir / "run";
  // Width 1: the exported rgb./depth. trunks are torchvision's resnet18 tensor for tensor.
  auto res = run_timclr("pretrain --learner timclr --shards " + learn_pair_cache().string() + " --out " + run.string() +
                        " --size 32 --batch 4 --width 1 --mlp-hidden 64 --proj-dim 32 --max-steps 1 --quiet");
  ASSERT_EQ(res.status, 0) << res.output;
  res = run_timclr("pretrain export " + run.string() + " --out " + (dir / "encoder.pt").string());
  ASSERT_EQ(res.status, 0) << res.output;
  res = run_command(test::torch_python() + " " + test::reference_script() + " export " + (dir / "encoder.pt").string());
  EXPECT_EQ(res.status, 0) << res.output;
}

TEST(PretrainRunner, UnimodalExportHoldsOnlyTheTrunkItTrained) {
  // A baseline on one modality leaves the other trunk and the fusion conv as initialised: they
  // are not exported, so `finetune --init` cannot take them for pretrained weights.
  ScratchDir dir("pretrain-export-unimodal");
  for (const char* modality : {"rgb", "depth"}) {
    const auto run = dir / (std::string("run-") + modality);
    auto res = run_timclr("pretrain --learner mocov3 --modality " + std::string(modality) + " --shards " +
                          learn_pair_cache().string() + " --out " + run.string() +
                          " --size 32 --batch 4 --width 0.125 --mlp-hidden 32 --proj-dim 16 --max-steps 1 --quiet");
    ASSERT_EQ(res.status, 0) << res.output;
    const auto file = dir / (std::string(modality) + ".pt");
    res = run_timclr("pretrain export " + run.string() + " --out " + file.string());
    ASSERT_EQ(res.status, 0) << res.output;
    const auto dict = read_state_dict(file);
    ASSERT_GT(dict.tensors.size(), 20u);
    for (const auto& [name, t] : dict.tensors) EXPECT_EQ(name.rfind(std::string(modality) + ".", 0), 0u) << name;
  }
}

TEST(PretrainRunner, BadInputIsAClearError) {
  ScratchDir dir("pretrain-bad");
  const auto run = dir / "run";
  auto res = run_timclr(tiny(run, {{"--size", "96"}}));
  EXPECT_EQ(res.status, 1);
  EXPECT_NE(res.output.find("larger than the cache's frames"), std::string::npos) << res.output;
  res = run_timclr(tiny(run, {{"--learner", "nosuch"}}));
  EXPECT_NE(res.status, 0);
  EXPECT_NE(res.output.find("unknown learner 'nosuch'"), std::string::npos) << res.output;
  res = run_timclr(tiny(run, {{"--no-such-option", "3"}}));
  EXPECT_NE(res.status, 0);
  // --resume with another setting names it.
  ASSERT_EQ(run_timclr(tiny(run, {{"--max-steps", "1"}})).status, 0);
  res = run_timclr(tiny(run, {{"--max-steps", "1"}, {"--resume", "-"}, {"--tau", "0.5"}}));
  EXPECT_EQ(res.status, 1);
  EXPECT_NE(res.output.find("another --tau"), std::string::npos) << res.output;
  res = run_timclr(tiny(run, {{"--max-steps", "1"}, {"--resume", "-"}, {"--seed", "3"}}));
  EXPECT_NE(res.output.find("another --seed"), std::string::npos) << res.output;
  // A second fresh run into the same directory is refused.
  res = run_timclr(tiny(run, {{"--max-steps", "1"}}));
  EXPECT_NE(res.output.find("already holds a run"), std::string::npos) << res.output;
  // A state dict whose shapes do not fit.
  ASSERT_FALSE(test::torch_python().empty());
  const auto wrong = (dir / "r34.pth").string();
  ASSERT_EQ(run_command(test::torch_python() +
                        " -c \"import torch, torchvision; torch.save(torchvision.models."
                        "resnet18().state_dict(), '" +
                        wrong + "')\"")
                .status,
            0);
  res = run_timclr(tiny(dir / "run2", {{"--init-rgb", wrong}}));  // width 0.125 vs torchvision's 64 channels
  EXPECT_EQ(res.status, 1);
  EXPECT_NE(res.output.find("do not fit the model"), std::string::npos) << res.output;
  // An incomplete cache.
  const auto broken = dir / "broken";
  fs::copy(learn_pair_cache(), broken, fs::copy_options::recursive);
  fs::remove(broken / "shard-00001.h5");
  res = run_timclr("pretrain --learner timclr --shards " + broken.string() + " --out " + (dir / "run3").string() +
                   " --size 32");
  EXPECT_EQ(res.status, 1);
  EXPECT_NE(res.output.find(broken.string()), std::string::npos) << res.output;
}

TEST(PretrainRunner, ListLearnersShowsEveryLearnerWithItsOptions) {
  const auto res = run_timclr("pretrain --list-learners");
  ASSERT_EQ(res.status, 0) << res.output;
  for (const char* s : {"timclr:", "mocov3:", "simclr:", "barlowtwins:", "trained by timclr finetune",
                        "--lambda-rgb-d (default 1.0)", "--lambda-offdiag (default 0.0051)", "--tau (default 0.2)"})
    EXPECT_NE(res.output.find(s), std::string::npos) << s << "\n" << res.output;
  // The detector is not in the learners' table: no row, no options of its own there.
  EXPECT_EQ(res.output.find("myolov4:"), std::string::npos) << res.output;
  EXPECT_EQ(res.output.find("--anchors"), std::string::npos) << res.output;
  EXPECT_EQ(res.output.find("--freeze"), std::string::npos) << res.output;
  // The encoders' own --depth-encoding (a depth trunk on ColorJet depth, for CJ-MYOLOv4).
  EXPECT_NE(res.output.find("--depth-encoding (default raw)"), std::string::npos) << res.output;
  EXPECT_TRUE(timclr::test::exits_saying(run_timclr("pretrain --learner myolov4 --shards x --out y"), 1,
                                         {"myolov4 is the detector (stage 2): timclr finetune trains it"}));
}

}  // namespace
}  // namespace timclr::learn
