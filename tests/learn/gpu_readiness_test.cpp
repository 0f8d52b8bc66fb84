// What a GPU node needs, checked on this CPU machine: one device per rank (a pure function of
// the launcher's variables and the visible device count), SyncBatchNorm statistics in float32
// that hold against float64 far from zero, a bounded number of device-to-host reads per training
// step (counted, and no other read in the hot-loop sources), and --deterministic.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "learn/learn_fixture.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "liblearn/backbones/batch_norm.hpp"
#include "liblearn/dist/group.hpp"
#include "liblearn/dist/launch_env.hpp"
#include "liblearn/pretrain/pretrain_job.hpp"
#include "liblearn/train/host_read.hpp"
#include "support/test_support.hpp"

namespace timclr::learn {
namespace {

namespace fs = std::filesystem;
using test::run_command;
using test::ScratchDir;

dist::Getenv env_of(std::map<std::string, std::string> vars) {
  return [vars](const std::string& name) -> std::optional<std::string> {
    const auto it = vars.find(name);
    if (it == vars.end()) return std::nullopt;
    return it->second;
  };
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

TEST(RankDevice, CudaMeansTheLocalRanksGpu) {
  EXPECT_FALSE(dist::rank_device("cpu", 3, 8).cuda);
  for (int local = 0; local < 4; ++local) {
    const auto d = dist::rank_device("cuda", local, 4);
    EXPECT_TRUE(d.cuda);
    EXPECT_EQ(d.index, local);
  }
  // One visible device (CUDA_VISIBLE_DEVICES per task, Slurm's --gpus-per-task=1) is every rank's.
  EXPECT_EQ(dist::rank_device("cuda", 3, 1).index, 0);
  const auto over = error_of([] { dist::rank_device("cuda", 4, 4); });
  EXPECT_NE(over.find("local rank 4 has no GPU of its own (4 visible)"), std::string::npos) << over;
  const auto none = error_of([] { dist::rank_device("cuda", 0, 0); });
  EXPECT_NE(none.find("no GPU is visible"), std::string::npos) << none;
  EXPECT_NE(error_of([] { dist::rank_device("tpu", 0, 1); }).find("unknown --device 'tpu'"), std::string::npos);
}

TEST(RankDevice, LocalRankComesFromTorchrunSlurmOrTheFlag) {
  dist::LaunchFlags none;
  EXPECT_EQ(dist::read_launch_env(none, env_of({{"RANK", "5"}, {"WORLD_SIZE", "8"}, {"LOCAL_RANK", "1"}})).local_rank,
            1);
  EXPECT_EQ(dist::read_launch_env(none, env_of({{"SLURM_PROCID", "6"},
                                                {"SLURM_NTASKS", "8"},
                                                {"SLURM_LOCALID", "2"},
                                                {"SLURM_JOB_NODELIST", "gpu[01-02]"}}))
                .local_rank,
            2);
  dist::LaunchFlags flag;
  flag.local_rank = 3;
  EXPECT_EQ(dist::read_launch_env(flag, env_of({{"RANK", "5"}, {"WORLD_SIZE", "8"}, {"LOCAL_RANK", "1"}})).local_rank,
            3);
  flag.local_rank = -1;
  EXPECT_NE(error_of([&] { dist::read_launch_env(flag, env_of({})); }).find("local rank -1 is negative"),
            std::string::npos);
  // The mapping the job uses: torchrun's 4 processes on a 4-GPU node take GPUs 0..3.
  for (int local = 0; local < 4; ++local) {
    const auto e = dist::read_launch_env(
        none,
        env_of({{"RANK", std::to_string(4 + local)}, {"WORLD_SIZE", "8"}, {"LOCAL_RANK", std::to_string(local)}}));
    EXPECT_EQ(dist::rank_device("cuda", e.local_rank, 4).index, local);
  }
}

std::shared_ptr<dist::Group> world_of_one() {
  const auto port = run_command(
      "/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind((\"127.0.0.1\", 0)); "
      "print(s.getsockname()[1])'");
  dist::LaunchEnv e;
  e.master_port = std::stoi(port.output);
  e.timeout = std::chrono::seconds(20);
  return dist::join(e, torch::kCPU);
}

TEST(SyncBatchNorm, Float32StatisticsHoldAgainstFloat64FarFromZero) {
  // Activations with a mean of 100 and unit spread: E[x²] − E[x]² in float32 loses ~1e-3 of the
  // variance here; Chan's combination of per-rank (mean, M2) keeps it to float32 rounding.
  auto group = world_of_one();
  torch::manual_seed(3);
  const auto x = torch::randn({16, 4, 12, 12}) + 100;
  const auto dy = torch::randn({16, 4, 12, 12});
  BatchNorm ours(4);
  {
    torch::NoGradGuard no_grad;
    ours->weight.uniform_(0.5, 1.5);
    ours->bias.uniform_(-1, 1);
  }
  // float64 reference on the same float32 inputs.
  const auto xd = x.to(torch::kDouble).requires_grad_(true);
  auto wd = ours->weight.detach().to(torch::kDouble).requires_grad_(true);
  auto bd = ours->bias.detach().to(torch::kDouble).requires_grad_(true);
  auto rmd = torch::zeros({4}, torch::kDouble), rvd = torch::ones({4}, torch::kDouble);
  const auto yd = torch::batch_norm(xd, wd, bd, rmd, rvd, true, 0.1, 1e-5, false);
  (yd * dy.to(torch::kDouble)).sum().backward();

  const auto xf = x.clone().requires_grad_(true);
  torch::Tensor y;
  {
    const dist::ScopedGroup scope(group.get());
    ours->train();
    y = ours->forward(xf);
    (y * dy).sum().backward();
  }
  EXPECT_EQ(y.scalar_type(), torch::kFloat);
  EXPECT_LT((y.to(torch::kDouble) - yd).abs().max().item<double>(), 1e-5);
  EXPECT_LT((xf.grad().to(torch::kDouble) - xd.grad()).abs().max().item<double>(), 1e-5);
  EXPECT_LT(((ours->running_mean.to(torch::kDouble) - rmd).abs() / rmd.abs()).max().item<double>(), 1e-5);
  EXPECT_LT(((ours->running_var.to(torch::kDouble) - rvd).abs() / rvd).max().item<double>(), 1e-5);
  EXPECT_GT(group->allreduce_bytes(), 0u);  // the synchronised path ran, not the fallback

  // The test can fail: the textbook float32 formula misses the float64 variance by far more.
  const std::vector<std::int64_t> dims{0, 2, 3};
  const auto naive = (x * x).mean(dims) - x.mean(dims).pow(2);
  const auto exact = xd.detach().var(dims, false);
  EXPECT_GT((naive.to(torch::kDouble) - exact).abs().max().item<double>(), 1e-4);
}

TEST(HostReads, APretrainStepReadsTheDeviceAtMostTwice) {
  // Counted at read_to_host, the one place the loop reads back: the step's losses, terms, finite
  // flag and gradient norm come in one read, however many layers and terms the model has.
  ScratchDir dir("host_reads");
  const auto run = [&](const std::string& name, std::int64_t steps) {
    nlohmann::json settings = {{"learner", "timclr"},
                               {"shards", test::learn_pair_cache().string()},
                               {"out", (dir.path() / name).string()},
                               {"size", 32},
                               {"batch", 8},
                               {"epochs", 4},
                               {"max-steps", steps},
                               {"warmup-epochs", 1},
                               {"threads", 1},
                               {"checkpoint-every", 1000},
                               {"learner-options", {{"width", 0.125}, {"mlp-hidden", 64}, {"proj-dim", 32}}}};
    const auto before = host_reads();
    run_pretrain(PretrainRequest{settings, false, true, {}});
    return host_reads() - before;
  };
  const auto two = run("two", 2), six = run("six", 6);
  // The per-step cost is the difference; whatever runs once per job cancels out.
  const double per_step = static_cast<double>(six - two) / 4.0;
  EXPECT_GE(per_step, 1.0);  // the counter sees the loop's read
  EXPECT_LE(per_step, 2.0) << six << " reads in 6 steps, " << two << " in 2";
}

TEST(HostReads, NoOtherDeviceReadInTheHotLoopSources) {
  // The files whose code runs every step. A device-to-host read there (.item(), .cpu(), a copy
  // to kCPU, a data_ptr or accessor) stalls a GPU pipeline; read_to_host is the one allowed.
  const fs::path src = TIMCLR_SOURCE_DIR;
  std::vector<fs::path> files = {"liblearn/dist/collectives.cpp",      "liblearn/train/runner.cpp",
                                 "liblearn/pretrain/pretrain_job.cpp", "liblearn/finetune/finetune_job.cpp",
                                 "liblearn/detect/myolov4.cpp",        "liblearn/detect/yolo_loss.cpp"};
  for (const auto* dir : {"liblearn/backbones", "liblearn/learners"})
    for (const auto& e : fs::directory_iterator(src / dir))
      if (e.path().extension() == ".cpp") files.push_back(fs::relative(e.path(), src));
  // Reads of tensors that live on the host by construction.
  const std::set<std::string> allowed = {
      // the targets' boxes come from the batch buffer on the host (finetune_job.cpp)
      "liblearn/detect/yolo_loss.cpp:  const auto rows = boxes.to(torch::kCPU, torch::kFloat).contiguous();",
      "liblearn/detect/yolo_loss.cpp:  const auto r = rows.accessor<float, 2>();",
  };
  const std::regex read(R"(\.item\s*[<(]|\.cpu\s*\(|kCPU|data_ptr|accessor\s*<)");
  for (const auto& f : files) {
    std::ifstream in(src / f);
    ASSERT_TRUE(in) << f;
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
      ++n;
      if (!std::regex_search(line, read)) continue;
      if (line.find("stage_to_device") != std::string::npos) continue;  // host → device
      EXPECT_TRUE(allowed.count(f.string() + ":" + line)) << f.string() << ":" << n << ": " << line;
    }
  }
}

TEST(Deterministic, IsAResumeFreeSettingThatRunsOnCpu) {
  ScratchDir dir("deterministic");
  const auto a = test::run_timclr(test::tiny_pretrain(dir.path() / "a", {{"--max-steps", "3"}}));
  ASSERT_EQ(a.status, 0) << a.output;
  const auto b =
      test::run_timclr(test::tiny_pretrain(dir.path() / "b", {{"--max-steps", "3"}, {"--deterministic", "true"}}));
  ASSERT_EQ(b.status, 0) << b.output;
  const auto ma = test::read_metrics(dir.path() / "a"), mb = test::read_metrics(dir.path() / "b");
  ASSERT_EQ(ma.size(), 3u);
  ASSERT_EQ(mb.size(), 3u);
  for (std::size_t i = 0; i < ma.size(); ++i) EXPECT_EQ(ma[i]["loss"], mb[i]["loss"]);  // CPU: already deterministic
  const auto config = nlohmann::json::parse(timclr::read_file(dir.path() / "b" / "config.json"));
  EXPECT_EQ(config["deterministic"], true);
}

}  // namespace
}  // namespace timclr::learn
