// Data-parallel training over c10d: the launch environment and each rank's device, SyncBatchNorm
// (float32 statistics against float64) and the gradient buckets in one process (a world of one), and real 2-process
// runs on loopback through scripts/launch-local: equal to one process on the global batch, a killed rank named by the
// survivor within the timeout, and resume after every rank was killed.
#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <thread>

#include <torch/torch.h>

#include "learn/learn_fixture.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "liblearn/backbones/batch_norm.hpp"
#include "liblearn/dist/gradient_sync.hpp"
#include "liblearn/dist/group.hpp"
#include "liblearn/dist/launch_env.hpp"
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

TEST(LaunchEnv, ReadsTorchrunVariables) {
  const auto e = dist::read_launch_env(
      {},
      env_of(
          {{"RANK", "3"}, {"WORLD_SIZE", "8"}, {"LOCAL_RANK", "1"}, {"MASTER_ADDR", "n7"}, {"MASTER_PORT", "1234"}}));
  EXPECT_EQ(e.rank, 3);
  EXPECT_EQ(e.world_size, 8);
  EXPECT_EQ(e.local_rank, 1);
  EXPECT_EQ(e.master_addr, "n7");
  EXPECT_EQ(e.master_port, 1234);
  EXPECT_TRUE(e.distributed());
  EXPECT_FALSE(dist::read_launch_env({}, env_of({})).distributed());
}

TEST(LaunchEnv, ReadsSlurmVariablesWithTheFirstNodeAsMaster) {
  const auto e = dist::read_launch_env({}, env_of({{"SLURM_PROCID", "5"},
                                                   {"SLURM_NTASKS", "8"},
                                                   {"SLURM_LOCALID", "1"},
                                                   {"SLURM_JOB_NODELIST", "gpu[03-05,09],cpu1"}}));
  EXPECT_EQ(e.rank, 5);
  EXPECT_EQ(e.world_size, 8);
  EXPECT_EQ(e.local_rank, 1);
  EXPECT_EQ(e.master_addr, "gpu03");
  EXPECT_EQ(e.master_port, 29500);
  EXPECT_EQ(e.source, "Slurm variables");
  EXPECT_EQ(dist::first_slurm_host("n1,n2"), "n1");
  EXPECT_EQ(dist::first_slurm_host("a[7]"), "a7");
  EXPECT_EQ(dist::first_slurm_host("rack1-[2-3]x"), "rack1-2x");
  // torchrun inside an sbatch job: torchrun's variables win.
  const auto t = dist::read_launch_env(
      {}, env_of({{"SLURM_PROCID", "0"}, {"SLURM_NTASKS", "1"}, {"RANK", "1"}, {"WORLD_SIZE", "2"}}));
  EXPECT_EQ(t.rank, 1);
  EXPECT_EQ(t.source, "torchrun variables");
}

TEST(LaunchEnv, FlagsOverrideAndBadValuesAreNamed) {
  dist::LaunchFlags f;
  f.rank = 1;
  f.world_size = 2;
  f.master = "10.0.0.1:4000";
  const auto e = dist::read_launch_env(f, env_of({{"RANK", "0"}, {"WORLD_SIZE", "4"}}));
  EXPECT_EQ(e.rank, 1);
  EXPECT_EQ(e.world_size, 2);
  EXPECT_EQ(e.master_addr, "10.0.0.1");
  EXPECT_EQ(e.master_port, 4000);
  const auto message = [](const dist::LaunchFlags& flags, std::map<std::string, std::string> vars) {
    try {
      dist::read_launch_env(flags, env_of(std::move(vars)));
    } catch (const DataError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({}, {{"RANK", "x"}, {"WORLD_SIZE", "2"}}).find("RANK=x: not an integer"), std::string::npos);
  EXPECT_NE(message({}, {{"RANK", "2"}, {"WORLD_SIZE", "2"}}).find("rank 2 is outside world size 2"),
            std::string::npos);
  EXPECT_NE(message({}, {{"RANK", "0"}}).find("RANK and WORLD_SIZE"), std::string::npos);
  EXPECT_NE(message({}, {{"SLURM_PROCID", "0"}, {"SLURM_NTASKS", "2"}}).find("SLURM_JOB_NODELIST"), std::string::npos);
  dist::LaunchFlags bad;
  bad.master = "host";
  EXPECT_NE(message(bad, {}).find("HOST:PORT"), std::string::npos);
}

// A world of one over real Gloo: the collectives' code paths run, and must leave the
// single-process numbers unchanged.
std::shared_ptr<dist::Group> world_of_one() {
  const auto port = run_command(
      "/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind((\"127.0.0.1\", 0)); "
      "print(s.getsockname()[1])'");
  dist::LaunchEnv e;
  e.master_port = std::stoi(port.output);
  e.timeout = std::chrono::seconds(20);
  return dist::join(e, torch::kCPU);
}

TEST(SyncBatchNorm, EqualsTorchBatchNormForwardBackwardAndRunningStats) {
  auto group = world_of_one();
  torch::manual_seed(0);
  const auto x = (torch::randn({6, 5, 4, 3}) * 3 + 1).requires_grad_(true);
  const auto dy = torch::randn({6, 5, 4, 3});
  BatchNorm ours(5);
  {
    torch::NoGradGuard no_grad;
    ours->weight.uniform_(0.5, 1.5);
    ours->bias.uniform_(-1, 1);
  }
  auto ref_w = ours->weight.detach().clone().requires_grad_(true);
  auto ref_b = ours->bias.detach().clone().requires_grad_(true);
  auto ref_rm = torch::zeros({5}), ref_rv = torch::ones({5});
  const auto x_ref = x.detach().clone().requires_grad_(true);
  const auto y_ref = torch::batch_norm(x_ref, ref_w, ref_b, ref_rm, ref_rv, true, 0.1, 1e-5, false);
  (y_ref * dy).sum().backward();

  torch::Tensor y;
  {
    const dist::ScopedGroup scope(group.get());
    ours->train();
    y = ours->forward(x);
    (y * dy).sum().backward();
  }
  EXPECT_LT((y - y_ref).abs().max().item<double>(), 1e-5);
  EXPECT_LT((x.grad() - x_ref.grad()).abs().max().item<double>(), 1e-5);
  EXPECT_LT((ours->weight.grad() - ref_w.grad()).abs().max().item<double>(), 1e-4);
  EXPECT_LT((ours->bias.grad() - ref_b.grad()).abs().max().item<double>(), 1e-4);
  EXPECT_LT((ours->running_mean - ref_rm).abs().max().item<double>(), 1e-6);
  EXPECT_LT((ours->running_var - ref_rv).abs().max().item<double>(), 1e-5);
  EXPECT_EQ(ours->num_batches_tracked.item<std::int64_t>(), 1);
  EXPECT_GT(group->allreduce_bytes(), 0u);  // the synchronised path ran, not the fallback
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

TEST(GradientSync, BucketsCarryAccumulatedGradientsAndSkipUnreachedParameters) {
  auto group = world_of_one();
  torch::manual_seed(1);
  torch::nn::Linear a(8, 16), b(16, 4), unused(3, 3);
  std::vector<torch::Tensor> params;
  for (auto* m : {a.ptr().get(), b.ptr().get(), unused.ptr().get()})
    for (const auto& p : m->parameters()) params.push_back(p);
  dist::GradientSync sync(*group, params, 200);  // 200 bytes: several buckets
  EXPECT_GE(sync.buckets(), 3u);
  const auto x1 = torch::randn({5, 8}), x2 = torch::randn({5, 8});
  const auto loss = [&](const torch::Tensor& x) { return b(torch::relu(a(x))).pow(2).mean(); };
  loss(x1).backward();  // an earlier micro-batch, not armed
  sync.arm();
  loss(x2).backward();
  sync.finish();
  // The reference: the same two backward passes without hooks.
  std::vector<torch::Tensor> got;
  for (auto& p : params) got.push_back(p.grad().defined() ? p.grad().clone() : torch::Tensor());
  for (auto& p : params) p.mutable_grad() = torch::Tensor();
  {
    torch::nn::Linear a2(a->options), b2(b->options);
    torch::NoGradGuard no_grad;
    a2->weight.copy_(a->weight);
    a2->bias.copy_(a->bias);
    b2->weight.copy_(b->weight);
    b2->bias.copy_(b->bias);
    torch::GradMode::set_enabled(true);
    const auto l2 = [&](const torch::Tensor& x) { return b2(torch::relu(a2(x))).pow(2).mean(); };
    l2(x1).backward();
    l2(x2).backward();
    const std::vector<torch::Tensor> want{a2->weight.grad(), a2->bias.grad(), b2->weight.grad(), b2->bias.grad()};
    for (std::size_t k = 0; k < want.size(); ++k) EXPECT_TRUE(torch::allclose(got[k], want[k], 1e-6, 1e-7)) << k;
  }
  EXPECT_FALSE(got[4].defined()) << "a parameter no loss reached got a gradient";
  EXPECT_FALSE(got[5].defined());
}

// ---- two processes on loopback ----

std::string launch(int ranks, const std::string& args) {
  return std::string(TIMCLR_SOURCE_DIR) + "/scripts/launch-local " + std::to_string(ranks) + " -- " + TIMCLR_BINARY +
         " " + args;
}

double max_abs_diff(const std::map<std::string, torch::Tensor>& a, const std::map<std::string, torch::Tensor>& b,
                    std::string* worst) {
  double out = 0;
  for (const auto& [name, t] : a) {
    if (!t.is_floating_point()) continue;
    const double d = (t - b.at(name)).abs().max().item<double>();
    if (d > out) {
      out = d;
      *worst = name;
    }
  }
  return out;
}

class TwoRanks : public ::testing::TestWithParam<std::string> {};

// 2 ranks × batch 4 against 1 rank × batch 8 over the same 3 global batches: the same losses at
// every step and the same weights after, to float tolerance (the ranks reduce in another order:
// SyncBN sums in float64, gradients averaged over 2). Stated tolerances: the first loss 1e-5
// relative (measured 4e-7), later losses 1e-4; weights 1e-3 absolute (measured 1.4e-4 for
// timclr after 3 LARS steps, 1.3e-6 for simclr; a wrong gradient scale moves them by ~0.1).
// "timclr-scaled" adds dynamic loss scaling that doubles its scale every step: the ranks carry
// their unscale check in the losses' all-reduce, and both runs log the same scale.
TEST_P(TwoRanks, EqualOneProcessOnTheGlobalBatch) {
  ScratchDir dir("dist-" + GetParam());
  const bool scaled = GetParam() == "timclr-scaled";
  std::map<std::string, std::string> o = {
      {"--learner", scaled ? "timclr" : GetParam()}, {"--max-steps", "3"}, {"--checkpoint-every", "1"}};
  if (scaled) {
    o["--loss-scale"] = "dynamic";
    o["--loss-scale-growth-interval"] = "1";
  }
  auto one = o, two = o;
  one["--out"] = (dir / "one").string();
  two["--out"] = (dir / "two").string();
  const auto r1 = test::run_timclr(test::tiny_pretrain(dir / "one", one));
  ASSERT_EQ(r1.status, 0) << r1.output;
  const auto r2 = run_command(launch(2, test::tiny_pretrain(dir / "two", two)) + " 2>&1");
  ASSERT_EQ(r2.status, 0) << r2.output;
  EXPECT_NE(r2.output.find("2 ranks"), std::string::npos) << r2.output;
  const auto m1 = test::read_metrics(dir / "one"), m2 = test::read_metrics(dir / "two");
  ASSERT_EQ(m1.size(), 3u);
  ASSERT_EQ(m2.size(), 3u);
  for (std::size_t s = 0; s < 3; ++s) {
    const double a = m1[s]["loss"].get<double>(), b = m2[s]["loss"].get<double>();
    EXPECT_NEAR(a, b, (s == 0 ? 1e-5 : 1e-4) * std::abs(a)) << "step " << s + 1;
    EXPECT_EQ(m2[s]["pairs_per_s"].is_number(), true);
    if (scaled) {
      EXPECT_EQ(m2[s]["loss_scale"].get<double>(), 65536.0 * std::pow(2.0, static_cast<double>(s + 1)));
      EXPECT_EQ(m1[s]["loss_scale"], m2[s]["loss_scale"]);
      EXPECT_EQ(m2[s]["skipped"].get<int>(), 0);
    }
  }
  std::string worst;
  const double d = max_abs_diff(test::checkpoint_model(dir / "one" / "checkpoint.pt"),
                                test::checkpoint_model(dir / "two" / "checkpoint.pt"), &worst);
  EXPECT_LT(d, 1e-3) << "worst tensor " << worst;
  std::cout << GetParam() << ": 2 ranks vs 1, largest weight difference " << d << " (" << worst << ")\n";
}

INSTANTIATE_TEST_SUITE_P(Learners, TwoRanks, ::testing::Values("timclr", "simclr", "timclr-scaled"),
                         [](const ::testing::TestParamInfo<std::string>& p) {
                           std::string name = p.param;
                           for (auto& ch : name)
                             if (ch == '-') ch = '_';
                           return name;
                         });

// Starts rank `rank` of 2 in the background; returns its PID.
int start_rank(int rank, int port, const std::string& args, const fs::path& log) {
  const auto res = run_command("RANK=" + std::to_string(rank) +
                               " WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=" + std::to_string(port) + " " +
                               TIMCLR_BINARY + " " + args + " > " + log.string() + " 2>&1 & echo $!");
  return std::stoi(res.output);
}

void wait_for_steps(const fs::path& run, std::size_t steps) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(3);
  while (std::chrono::steady_clock::now() < deadline) {
    try {
      if (fs::exists(run / "metrics.jsonl") && test::read_metrics(run).size() >= steps) return;
    } catch (const std::exception&) {  // a line being written
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  FAIL() << "the run never reached step " << steps;
}

TEST(Distributed, AKilledRankMakesTheOtherFailNamingItWithinTheTimeout) {
  ScratchDir dir("dist-kill");
  const auto args = test::tiny_pretrain(dir / "run", {{"--epochs", "400"}, {"--dist-timeout", "20"}});
  const int port = test::free_port();
  const int p0 = start_rank(0, port, args, dir / "rank0.log");
  const int p1 = start_rank(1, port, args, dir / "rank1.log");
  wait_for_steps(dir / "run", 2);
  ::kill(p1, SIGKILL);
  const auto killed = std::chrono::steady_clock::now();
  // Rank 0 must end by itself, with an error, well inside the 20 s timeout.
  const auto res = run_command("for i in $(seq 600); do kill -0 " + std::to_string(p0) +
                               " 2>/dev/null || exit 0; sleep 0.05; done; exit 1");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
  if (res.status != 0) ::kill(p0, SIGKILL);
  ASSERT_EQ(res.status, 0) << "rank 0 still runs 30 s after rank 1 was killed";
  const auto log = read_file(dir / "rank0.log");
  EXPECT_NE(log.find("rank 1 has stopped"), std::string::npos) << log;
  EXPECT_NE(log.find("error"), std::string::npos) << log;
  EXPECT_LT(seconds, 25.0) << log;
  std::cout << "rank 0 exited " << seconds << " s after rank 1 was killed: " << log.substr(log.rfind("timclr")) << "\n";
}

TEST(Distributed, ALoneRankFailsTheRendezvousNamingTheMaster) {
  ScratchDir dir("dist-alone");
  const int port = test::free_port();
  const auto started = std::chrono::steady_clock::now();
  const auto res =
      run_command("RANK=0 WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=" + std::to_string(port) + " " +
                  TIMCLR_BINARY + " " + test::tiny_pretrain(dir / "run", {{"--dist-timeout", "2"}}) + " 2>&1");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  EXPECT_EQ(res.status, 1) << res.output;
  EXPECT_NE(res.output.find("could not meet the other ranks at 127.0.0.1:" + std::to_string(port)), std::string::npos)
      << res.output;
  EXPECT_LT(seconds, 30.0);
}

// Ranks started with different settings: both stop at once, naming the setting and both values,
// before any collective could see tensors of different shapes (which Gloo answers with abort).
TEST(Distributed, RanksWithDifferentSettingsBothFailNamingTheSetting) {
  ScratchDir dir("dist-mismatch");
  const int port = test::free_port();
  const auto started = std::chrono::steady_clock::now();
  const int p0 = start_rank(0, port, test::tiny_pretrain(dir / "run", {{"--width", "0.125"}}), dir / "rank0.log");
  const int p1 = start_rank(1, port, test::tiny_pretrain(dir / "run", {{"--width", "0.25"}}), dir / "rank1.log");
  int status[2] = {-1, -1};
  for (int r = 0; r < 2; ++r) {
    const auto pid = std::to_string(r == 0 ? p0 : p1);
    const auto res =
        run_command("for i in $(seq 400); do kill -0 " + pid + " 2>/dev/null || exit 0; sleep 0.05; done; exit 1");
    if (res.status != 0) ::kill(r == 0 ? p0 : p1, SIGKILL);
    status[r] = res.status;
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  for (int r = 0; r < 2; ++r) {
    ASSERT_EQ(status[r], 0) << "rank " << r << " still runs after 20 s";
    const auto log = read_file(dir / ("rank" + std::to_string(r) + ".log"));
    EXPECT_NE(log.find("the ranks were started with different settings: --width is 0.125 on rank 0 but 0.25 on rank 1"),
              std::string::npos)
        << log;
    EXPECT_EQ(log.find("terminate"), std::string::npos) << log;
  }
  EXPECT_LT(seconds, 5.0);
  std::cout << "both ranks stopped " << seconds << " s after the start\n";
}

// Detection finetuning on 2 ranks: one run directory, written by rank 0, with every step.
TEST(Distributed, FinetunesOnTwoRanks) {
  ScratchDir dir("dist-finetune");
  const auto data = test::learn_detection_fixture() / "train";
  const auto res =
      run_command(launch(2, "finetune --quiet --data " + data.string() + " --out " + (dir / "run").string() +
                                " --size 64 --batch 4 --nominal-batch 4 --width 0.125 --max-steps 2 "
                                "--threads 1") +
                  " 2>&1");
  ASSERT_EQ(res.status, 0) << res.output;
  EXPECT_NE(res.output.find("2 ranks"), std::string::npos) << res.output;
  EXPECT_EQ(res.output.find("[rank 1] finetune:"), std::string::npos) << "rank 1 printed a summary: " << res.output;
  const auto m = test::read_metrics(dir / "run");
  ASSERT_EQ(m.size(), 2u);
  EXPECT_TRUE(m[1].contains("comm_wait"));
  EXPECT_TRUE(fs::exists(dir / "run" / "checkpoint.pt"));
}

TEST(Distributed, ResumesAfterEveryRankWasKilled) {
  ScratchDir dir("dist-resume");
  const std::map<std::string, std::string> o = {{"--max-steps", "12"}, {"--checkpoint-every", "2"}};
  const auto ref = run_command(launch(2, test::tiny_pretrain(dir / "ref", o)) + " 2>&1");
  ASSERT_EQ(ref.status, 0) << ref.output;
  const auto args = test::tiny_pretrain(dir / "run", o);
  const int port = test::free_port();
  const int p0 = start_rank(0, port, args, dir / "rank0.log");
  const int p1 = start_rank(1, port, args, dir / "rank1.log");
  wait_for_steps(dir / "run", 5);
  ::kill(p0, SIGKILL);
  ::kill(p1, SIGKILL);
  run_command("while kill -0 " + std::to_string(p0) + " 2>/dev/null || kill -0 " + std::to_string(p1) +
              " 2>/dev/null; do sleep 0.05; done");
  const auto done_before = test::read_metrics(dir / "run").size();
  ASSERT_LT(done_before, 12u) << "killed too late to test resume";
  const auto res = run_command(launch(2, test::tiny_pretrain(dir / "run", o) + " --resume") + " 2>&1");
  ASSERT_EQ(res.status, 0) << res.output;
  // Exact resume: the same losses as the uninterrupted 2-rank run from the checkpoint on.
  const auto m = test::read_metrics(dir / "run"), r = test::read_metrics(dir / "ref");
  ASSERT_EQ(r.size(), 12u);
  ASSERT_EQ(m.back()["step"].get<int>(), 12);
  for (const auto& rec : m) {
    const auto s = rec["step"].get<std::size_t>();
    EXPECT_EQ(rec["loss"].get<double>(), r[s - 1]["loss"].get<double>()) << "step " << s;
  }
  std::string worst;
  EXPECT_EQ(max_abs_diff(test::checkpoint_model(dir / "ref" / "checkpoint.pt"),
                         test::checkpoint_model(dir / "run" / "checkpoint.pt"), &worst),
            0.0)
      << worst;
}

}  // namespace
}  // namespace timclr::learn
