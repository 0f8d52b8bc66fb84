// Hostile run directories and settings on the learner side: damaged or edited checkpoints,
// edited config.json, thread counts and timeouts out of proportion, lone ranks and ports in use.
// Each is an error naming the file or flag and the fix, with status 1.
#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <thread>
#include <vector>

#include "learn/learn_fixture.hpp"
#include "libdata/core/files.hpp"
#include "support/test_support.hpp"

namespace timclr::learn {
namespace {

namespace fs = std::filesystem;
using test::run_command;
using test::run_timclr;
using test::ScratchDir;

std::string hostile_script() {
  const std::string script = test::reference_script();
  return "/usr/bin/python3 " + script.substr(0, script.rfind('/')) + "/hostile_pickles.py";
}

// A finished 8-step run to damage (copied per test).
fs::path finished_run(const ScratchDir& dir) {
  const auto run = dir / "run";
  const auto res = run_timclr(test::tiny_pretrain(run, {{"--max-steps", "8"}, {"--checkpoint-every", "4"}}));
  EXPECT_EQ(res.status, 0) << res.output;
  return run;
}

std::string resume(const fs::path& run) {
  return test::tiny_pretrain(run, {{"--max-steps", "8"}, {"--checkpoint-every", "4"}, {"--resume", "-"}});
}

// Detection shards given to pretraining are named as what they are, with the command that reads them.
TEST(HostileRuns, DetectionShardsGivenAsAPairCacheAreNamed) {
  ScratchDir dir("hostile-run-detection-shards");
  const auto r = run_timclr(
      test::tiny_pretrain(dir / "run", {{"--shards", (test::learn_detection_fixture() / "train").string()}}));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("a detection-shard folder (written by `timclr labels shards`), not a pair cache"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("finetune --data"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("missing key 'format'"), std::string::npos) << r.output;
}

TEST(HostileRuns, ABitFlipInTheCheckpointIsCaughtByItsCrc) {
  ScratchDir dir("hostile-run-crc");
  const auto run = finished_run(dir);
  auto bytes = read_file(run / "checkpoint.pt");
  bytes[bytes.size() / 2] ^= 0x04;  // inside some tensor's record
  write_file_atomic(run / "checkpoint.pt", bytes);
  for (const auto& cmd : {resume(run), "pretrain export " + run.string() + " --out " + (dir / "e.pt").string()}) {
    const auto res = run_timclr(cmd);
    EXPECT_EQ(res.status, 1) << res.output;
    EXPECT_NE(res.output.find("checkpoint.pt: record"), std::string::npos) << res.output;
    EXPECT_NE(res.output.find("fails its CRC-32 check"), std::string::npos) << res.output;
    EXPECT_EQ(res.output.find("Exception raised from"), std::string::npos) << res.output;
  }
  EXPECT_FALSE(fs::exists(dir / "e.pt"));
}

TEST(HostileRuns, AHostileCheckpointIsReadByTheBoundedReader) {
  // checkpoint.pt went through libtorch's pickle_load, which checks no bounds: an offset near 2^62
  // exported the heap before the storage. It is now the reader of every other torch.save file.
  ScratchDir dir("hostile-run-reader");
  const auto run = finished_run(dir);
  ASSERT_EQ(run_command(hostile_script() + " " + dir.path().string()).status, 0);
  fs::copy_file(dir / "offset_wrap.pt", run / "checkpoint.pt", fs::copy_options::overwrite_existing);
  auto res = run_timclr(resume(run));
  EXPECT_EQ(res.status, 1) << res.output;
  EXPECT_NE(res.output.find("reaches element"), std::string::npos) << res.output;
  // A checkpoint linked to /dev/zero was read until bad_alloc.
  fs::remove(run / "checkpoint.pt");
  fs::create_symlink("/dev/zero", run / "checkpoint.pt");
  res = run_timclr(resume(run));
  EXPECT_EQ(res.status, 1) << res.output;
  EXPECT_NE(res.output.find("not a regular file"), std::string::npos) << res.output;
}

TEST(HostileRuns, EditedTensorsWithAFreshCrcFailTheDigest) {
  ScratchDir dir("hostile-run-digest");
  const auto run = finished_run(dir);
  ASSERT_EQ(run_command(hostile_script() + " flip " + (run / "checkpoint.pt").string() + " data/0").status, 0);
  const auto res = run_timclr(resume(run));
  EXPECT_EQ(res.status, 1) << res.output;
  EXPECT_NE(res.output.find("do not match the digest they were saved with"), std::string::npos) << res.output;
}

TEST(HostileRuns, ACheckpointStepOutsideTheRunIsRefused) {
  ScratchDir dir("hostile-run-step");
  const auto run = finished_run(dir);
  // "step":8 -> "step":9 keeps the pickle's string length; the run has 8 steps.
  ASSERT_EQ(run_command(hostile_script() + " replace " + (run / "checkpoint.pt").string() +
                        " data.pkl '\"step\":8' '\"step\":9'")
                .status,
            0);
  const auto res = run_timclr(resume(run));
  EXPECT_EQ(res.status, 1) << res.output;
  EXPECT_NE(res.output.find("its step 9 is outside its own 0..8 steps"), std::string::npos) << res.output;
}

TEST(HostileRuns, AnEditedConfigIsRefusedOnResumeNamingTheSetting) {
  ScratchDir dir("hostile-run-config");
  const auto run = dir / "run";
  ASSERT_EQ(run_timclr(test::tiny_pretrain(run, {{"--max-steps", "4"}, {"--checkpoint-every", "2"}})).status, 0);
  auto config = nlohmann::json::parse(read_file(run / "config.json"));
  config["lr"] = config["lr"].get<double>() * 2;
  write_file_atomic(run / "config.json", config.dump(2));
  const auto res = run_timclr("pretrain --resume --out " + run.string() + " --config " +
                              (run / "config.json").string() + " --quiet");
  EXPECT_EQ(res.status, 1) << res.output;
  EXPECT_NE(res.output.find("differ from those its checkpoint was saved with"), std::string::npos) << res.output;
  EXPECT_NE(res.output.find("--lr"), std::string::npos) << res.output;
}

TEST(HostileRuns, ThreadCountsAndTimeoutsOutOfProportionAreRefused) {
  ScratchDir dir("hostile-run-flags");
  const auto cores = std::max(1u, std::thread::hardware_concurrency());
  const auto many = std::to_string(4 * cores + 1);
  const auto threads = run_timclr(test::tiny_pretrain(dir / "a", {{"--threads", many}}));
  EXPECT_EQ(threads.status, 1) << threads.output;
  EXPECT_NE(threads.output.find("--threads " + many + " is more than 4 per core"), std::string::npos) << threads.output;
  EXPECT_FALSE(fs::exists(dir / "a" / "config.json"));
  const auto data = run_timclr(test::tiny_pretrain(dir / "b", {{"--data-threads", many}}));
  EXPECT_NE(data.output.find("--data-threads " + many), std::string::npos) << data.output;
  const auto timeout = run_timclr(test::tiny_pretrain(dir / "c", {{"--dist-timeout", "1e300"}}));
  EXPECT_EQ(timeout.status, 1) << timeout.output;
  EXPECT_NE(timeout.output.find("at most a week"), std::string::npos) << timeout.output;
}

TEST(HostileRuns, ALoneRankFailsAtItsTimeoutAndABusyPortAtOnce) {
  ScratchDir dir("hostile-run-rendezvous");
  const auto env = [](int port) {
    return "RANK=0 WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=" + std::to_string(port) + " ";
  };
  // The job's start (cache verification) before the rendezvous, measured alone.
  const auto t0 = std::chrono::steady_clock::now();
  const int port = test::free_port();
  const auto lone = run_command(env(port) + TIMCLR_BINARY + " " +
                                test::tiny_pretrain(dir / "a", {{"--dist-timeout", "3"}}) + " 2>&1");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(lone.status, 1) << lone.output;
  EXPECT_NE(lone.output.find("1 of 2 ranks arrived"), std::string::npos) << lone.output;
  EXPECT_LT(seconds, 3.0 + 3.0) << lone.output;  // was 2 x the timeout + start-up
  std::cout << "a lone rank with --dist-timeout 3 ended after " << seconds << " s\n";

  // A port held by another process.
  const auto holder = run_command(
      "/usr/bin/python3 -c 'import socket, time; s = socket.socket(); s.bind((\"127.0.0.1\", 0)); s.listen(); "
      "print(s.getsockname()[1], flush=True); time.sleep(30)' > " +
      (dir / "port").string() + " & echo $!");
  std::string held;
  for (int i = 0; i < 100 && held.empty(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    held = read_file(dir / "port");
  }
  ASSERT_FALSE(held.empty());
  const auto t1 = std::chrono::steady_clock::now();
  const auto busy = run_command(env(std::stoi(held)) + TIMCLR_BINARY + " " +
                                test::tiny_pretrain(dir / "b", {{"--dist-timeout", "20"}}) + " 2>&1");
  const double busy_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  ::kill(std::stoi(holder.output), SIGKILL);
  EXPECT_EQ(busy.status, 1) << busy.output;
  EXPECT_NE(busy.output.find("the port is in use"), std::string::npos) << busy.output;
  EXPECT_LT(busy_s, 10.0) << busy.output;
}

TEST(HostileRuns, AStrayRankPointedAtARunningJobFailsAtOnce) {
  ScratchDir dir("hostile-run-stray");
  const int port = test::free_port();
  const auto args = test::tiny_pretrain(dir / "run", {{"--epochs", "400"}, {"--dist-timeout", "20"}});
  std::vector<int> pids;
  for (int r = 0; r < 2; ++r)
    pids.push_back(std::stoi(run_command("RANK=" + std::to_string(r) +
                                         " WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=" + std::to_string(port) +
                                         " " + TIMCLR_BINARY + " " + args + " > /dev/null 2>&1 & echo $!")
                                 .output));
  for (int i = 0;
       i < 2400 && !(fs::exists(dir / "run" / "metrics.jsonl") && !read_file(dir / "run" / "metrics.jsonl").empty());
       ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  const auto t0 = std::chrono::steady_clock::now();
  const auto stray =
      run_command("RANK=1 WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=" + std::to_string(port) + " " +
                  TIMCLR_BINARY + " " + test::tiny_pretrain(dir / "stray", {{"--dist-timeout", "20"}}) + " 2>&1");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (const int pid : pids) ::kill(pid, SIGKILL);
  EXPECT_EQ(stray.status, 1) << stray.output;
  EXPECT_NE(stray.output.find("where all ranks have already met"), std::string::npos) << stray.output;
  EXPECT_LT(seconds, 10.0) << stray.output;
}

}  // namespace
}  // namespace timclr::learn
