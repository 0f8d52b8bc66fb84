// A researcher's first run, as a log sees it: the start summary, progress lines while output is
// not a terminal, the rounded end summary, metrics.csv, a finished run resumed, the defaults a
// small CPU run gets (AdamW, heads that follow --width, a holdout of at least one video), the
// validation hook, and results that keep the user's own COCO ids and names.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include <nlohmann/json.hpp>

#include "libdata/core/files.hpp"
#include "liblearn/pretrain/pair_sources.hpp"
#include "support/test_support.hpp"
#include "tests/learn/learn_fixture.hpp"

namespace fs = std::filesystem;
using timclr::read_json;
using timclr::test::exits_saying;
using timclr::test::learn_detection_fixture;
using timclr::test::learn_pair_cache;
using timclr::test::run_timclr;
using timclr::test::ScratchDir;
using timclr::test::tiny_pretrain;

namespace {

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// tiny_pretrain's command with its --quiet taken out: a run as a log sees it.
std::string loud(std::string cmd) {
  const auto at = cmd.find(" --quiet");
  if (at != std::string::npos) cmd.erase(at, 8);
  return cmd;
}

std::vector<std::string> lines_of(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

}  // namespace

TEST(FirstRun, APretrainLogShowsItsPlanItsProgressAndARoundedSummary) {
  ScratchDir dir("first-pretrain");
  const auto run = dir / "run";
  // --quiet is off: the output is a pipe, as a Slurm log is.
  auto r = run_timclr(loud(tiny_pretrain(run, {{"--log-every", "0.001"}, {"--max-steps", "6"}})) + " 2>&1");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const auto* line : {"data: ", " pairs from 12 videos; ", "holdout: ", " videos (--holdout 0.1)", "steps: 6 (",
                           "device: cpu, 1 threads", "run: "})
    EXPECT_NE(r.output.find(line), std::string::npos) << line << "\n" << r.output;
  // One plain line per step at this interval: step, epoch, loss, lr, rate, an h:mm:ss ETA.
  EXPECT_GE(count_of(r.output, "train: "), 5u) << r.output;
  EXPECT_TRUE(std::regex_search(
      r.output,
      std::regex(R"(train: \d/6 steps  epoch \d+/\d+  loss [0-9.]+  lr [0-9.e-]+  [0-9.]+ steps/s  ETA 0:00:\d\d)")))
      << r.output;
  EXPECT_EQ(r.output.find('\r'), std::string::npos) << r.output;
  // The end: rounded, not 0.678711 %.
  EXPECT_TRUE(std::regex_search(
      r.output, std::regex(R"(pretrain: step 6 of 6, 6 run in 0:00:\d\d \([0-9.]+ steps/s, )"
                           R"([0-9]+\.[0-9] pairs/s\), last loss [0-9.]+, data wait [0-9]+\.[0-9] % )")))
      << r.output;
  // metrics.csv beside metrics.jsonl: a header and one row per step.
  const auto csv = lines_of(run / "metrics.csv");
  ASSERT_EQ(csv.size(), 7u);
  EXPECT_EQ(csv[0].rfind("step,epoch,loss,lr,", 0), 0u) << csv[0];
  EXPECT_EQ(csv[6].rfind("6,", 0), 0u) << csv[6];
  // A finished run resumed says so and trains nothing.
  r = run_timclr("pretrain --out " + run.string() + " --resume 2>&1");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("had finished (step 6 of 6): nothing left to train"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("pretrain: finished before, at step 6 of 6 (last loss "), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("steps/s"), std::string::npos) << r.output;
  EXPECT_EQ(lines_of(run / "metrics.csv").size(), 7u);
  // A resume of a folder that holds no run names the folder, not --shards.
  r = run_timclr("pretrain --out " + (dir / "nothere").string() + " --resume");
  EXPECT_TRUE(exits_saying(r, 1, {"nothere: nothing to resume (no config.json", "start the run without --resume"}));
  EXPECT_EQ(r.output.find("--shards CACHE is required"), std::string::npos) << r.output;
}

TEST(FirstRun, PretrainDefaultsSuitACpuAndFollowTheWidth) {
  ScratchDir dir("first-defaults");
  // No --optimizer, no --lr, no --mlp-hidden or --proj-dim: AdamW at 1e-3 x batch / 32 on a CPU,
  // heads scaled by --width 0.125 (4096 -> 512, 256 -> 32).
  auto r = run_timclr(tiny_pretrain(dir / "run", {{"--max-steps", "1"}, {"--mlp-hidden", ""}, {"--proj-dim", ""}}));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto c = read_json(dir / "run" / "config.json");
  EXPECT_EQ(c["optimizer"], "adamw");
  EXPECT_DOUBLE_EQ(c["lr"].get<double>(), 1e-3 * 8 / 32);
  EXPECT_EQ(c["learner-options"]["mlp-hidden"], 512);
  EXPECT_EQ(c["learner-options"]["proj-dim"], 32);
  // A flag given wins over the scaling; lars stays one flag away.
  r = run_timclr(tiny_pretrain(dir / "run2",
                               {{"--max-steps", "1"}, {"--mlp-hidden", "100"}, {"--optimizer", "lars"}, {"--lr", ""}}));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto c2 = read_json(dir / "run2" / "config.json");
  EXPECT_EQ(c2["learner-options"]["mlp-hidden"], 100);
  EXPECT_EQ(c2["optimizer"], "lars");
  EXPECT_DOUBLE_EQ(c2["lr"].get<double>(), 0.6 * 8 / 256);
}

TEST(FirstRun, HoldoutKeepsAtLeastOneWholeVideo) {
  std::set<std::string> eight;
  for (int k = 0; k < 8; ++k) eight.insert("video" + std::to_string(k));
  std::size_t by_draw = 0;
  for (const auto& v : eight) by_draw += timclr::learn::held_out(v, 0.01);
  ASSERT_EQ(by_draw, 0u);  // what a 1 % holdout of 8 videos drew before: none
  const auto held = timclr::learn::held_out_videos(eight, 0.01);
  ASSERT_EQ(held.size(), 1u);
  EXPECT_EQ(timclr::learn::held_out_videos(eight, 0.0).size(), 0u);
  EXPECT_EQ(timclr::learn::held_out_videos({"only"}, 0.5).size(), 0u);
  // Where the draw holds some out, those are kept exactly.
  std::set<std::string> many;
  for (int k = 0; k < 400; ++k) many.insert("v" + std::to_string(k));
  std::set<std::string> drawn;
  for (const auto& v : many)
    if (timclr::learn::held_out(v, 0.1)) drawn.insert(v);
  EXPECT_EQ(timclr::learn::held_out_videos(many, 0.1), drawn);
  // In a run: --holdout 0.01 of the fixture's 12 videos holds out one, and says so.
  ScratchDir dir("first-holdout");
  const auto r = run_timclr(loud(tiny_pretrain(dir / "run", {{"--max-steps", "1"}, {"--holdout", "0.01"}})) + " 2>&1");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("holdout: 1 of 12 videos"), std::string::npos) << r.output;
  EXPECT_EQ(read_json(dir / "run" / "holdout.json")["held_out_samples"].size(), 1u);
}

TEST(FirstRun, FinetuneValidatesEveryNStepsAndKeepsTheUsersCocoIds) {
  ScratchDir dir("first-finetune");
  const auto f = learn_detection_fixture();
  const auto run = dir / "run";
  auto r = run_timclr("finetune --data " + (f / "train").string() + " --val " + (f / "test").string() +
                      " --val-every 2 --out " + run.string() +
                      " --size 64 --width 0.125 --batch 4 --nominal-batch 4 --epochs 40 --warmup-epochs 1 "
                      "--max-steps 5 --threads 1 --log-every 0.001 2>&1");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("data: " + (f / "train").string() + ": "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("val: " + (f / "test").string() + ", every 2 steps and at the end"), std::string::npos)
      << r.output;
  const auto val = lines_of(run / "val.jsonl");
  ASSERT_EQ(val.size(), 3u);  // steps 2, 4 and 5 (the end)
  std::vector<int> steps;
  for (const auto& line : val) steps.push_back(nlohmann::json::parse(line)["step"].get<int>());
  EXPECT_EQ(steps, (std::vector<int>{2, 4, 5}));
  EXPECT_EQ(read_json(run / "val-metrics.json")["step"], 5);
  EXPECT_TRUE(fs::exists(run / "metrics.csv"));
  EXPECT_NE(lines_of(run / "metrics.csv")[0].find(",box,"), std::string::npos);

  // detect on a folder with the user's COCO file: the results carry its ids and its file names,
  // folder included, as the user wrote them.
  const auto split = read_json(f / "split.json");
  fs::create_directories(dir / "imgs");
  nlohmann::json coco = {{"images", nlohmann::json::array()},
                         {"annotations", nlohmann::json::array()},
                         {"categories", {{{"id", 1}, {"name", "person"}}}}};
  for (int k = 0; k < 3; ++k) {
    const auto& im = split["images"][k];
    const fs::path src = f / "people" / im["rgb"].get<std::string>();
    const std::string name = "cam_" + std::to_string(k) + src.extension().string();
    fs::copy_file(src, dir / "imgs" / name);
    coco["images"].push_back(
        {{"id", 9000 + 11 * k}, {"file_name", "imgs/" + name}, {"width", im["width"]}, {"height", im["height"]}});
  }
  timclr::write_json_atomic(dir / "mine.json", coco);
  r = run_timclr("detect --model " + run.string() + " --rgb " + (dir / "imgs").string() + " --coco " +
                 (dir / "mine.json").string() + " --score 0.0001 --json " + (dir / "dt.json").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto dt = read_json(dir / "dt.json");
  ASSERT_FALSE(dt.empty());
  std::set<int> ids;
  for (const auto& d : dt) {
    ids.insert(d["image_id"].get<int>());
    EXPECT_EQ(d["file_name"].get<std::string>().rfind("imgs/cam_", 0), 0u) << d.dump();
  }
  for (const int id : ids) EXPECT_TRUE(id == 9000 || id == 9011 || id == 9022) << id;
  const auto listed = read_json(dir / "dt.images.json");
  EXPECT_EQ(listed[1]["id"], 9011);
  EXPECT_EQ(listed[1]["file_name"], "imgs/cam_1" + fs::path(listed[1]["rgb"].get<std::string>()).extension().string());
  // An image the COCO file does not list is named.
  fs::copy_file(dir / "imgs" / fs::path(listed[0]["rgb"].get<std::string>()).filename(), dir / "imgs" / "stray.png");
  r = run_timclr("detect --model " + run.string() + " --rgb " + (dir / "imgs").string() + " --coco " +
                 (dir / "mine.json").string() + " --json " + (dir / "dt2.json").string());
  EXPECT_TRUE(exits_saying(r, 1, {"mine.json", "no image with file_name 'stray.png'"}));
}

// The Python example of schemas/pretrain-run.md, copied as a user would, on an export at width
// 1/8: it builds the RGB trunk at the export's width and loads every rgb.* tensor into it.
TEST(FirstRun, ThePythonSnippetForTheEncoderRunsAtAnyWidth) {
  const auto python = timclr::test::torch_python();
  ASSERT_FALSE(python.empty());
  ScratchDir dir("first-snippet");
  auto r = run_timclr(tiny_pretrain(dir / "run", {{"--max-steps", "1"}}));
  ASSERT_EQ(r.status, 0) << r.output;
  r = run_timclr("pretrain export " + (dir / "run").string() + " --out " + (dir / "encoder.pt").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string doc = timclr::read_file(fs::path(TIMCLR_SOURCE_DIR) / "schemas" / "pretrain-run.md");
  const auto start = doc.find("```python\n"), end = doc.find("```", start + 10);
  ASSERT_NE(start, std::string::npos);
  timclr::write_file_atomic(dir / "snippet.py", doc.substr(start + 10, end - start - 10));
  r = timclr::test::run_command(python + " " + (dir / "snippet.py").string() + " " + (dir / "encoder.pt").string() +
                                " 2>&1");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("width 0.125: 60 RGB tensors loaded, 52 left at their init"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("C3 map of a 224 px image: (1, 16, 28, 28)"), std::string::npos) << r.output;
}
