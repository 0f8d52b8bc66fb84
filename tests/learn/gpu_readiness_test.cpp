// What a GPU node needs from the training loop, checked on this CPU machine: a bounded number of
// device-to-host reads per step (counted, and no other read in the hot-loop sources) and
// --deterministic. The device of each rank and SyncBatchNorm's float32 statistics are tested
// in distributed_test.cpp.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "learn/learn_fixture.hpp"
#include "libdata/core/files.hpp"
#include "liblearn/pretrain/pretrain_job.hpp"
#include "liblearn/train/host_read.hpp"
#include "support/test_support.hpp"

namespace timclr::learn {
namespace {

namespace fs = std::filesystem;
using test::ScratchDir;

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
