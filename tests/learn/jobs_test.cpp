// The jobs the learner verbs call, called as a library (no CLI): detect on a user's images
// (deploy/detect_job.hpp), eval --model (finetune/eval_job.hpp) and pretrain eval
// (pretrain/pretrain_eval_job.hpp), with what each returns and writes and the errors that name
// the file, the line or the device.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "libdata/annotations/dataset.hpp"
#include "libdata/annotations/operations/operations.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/eval/coco_results.hpp"
#include "liblearn/deploy/detect_job.hpp"
#include "liblearn/finetune/eval_job.hpp"
#include "liblearn/finetune/torch_backend.hpp"
#include "liblearn/pretrain/pretrain_eval_job.hpp"
#include "support/test_support.hpp"
#include "tests/learn/learn_fixture.hpp"

namespace timclr::learn {
namespace {

namespace fs = std::filesystem;
using test::learn_detection_fixture;
using test::run_timclr;
using test::ScratchDir;

// One finetune step on the fixture's train split, shared by the tests here.
fs::path tiny_detector() {
  static const fs::path run = [] {
    const auto f = learn_detection_fixture();
    const fs::path out = fs::temp_directory_path() / ("timclr-jobs-detector-" + std::to_string(::getpid()));
    fs::remove_all(out);
    const auto r = run_timclr("finetune --quiet --data " + (f / "train").string() + " --out " + out.string() +
                              " --size 64 --width 0.125 --batch 4 --nominal-batch 4 --max-steps 2 --threads 1 "
                              "--data-threads 1");
    if (r.status != 0) throw std::runtime_error(r.output);
    return out;
  }();
  return run;
}

// How often `needle` occurs in `text`.
std::size_t count_of(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (auto at = text.find(needle); at != std::string::npos; at = text.find(needle, at + needle.size())) ++n;
  return n;
}

TEST(Jobs, DetectOnAFolderKeepsTheUsersCocoIdsAndWritesResultsEvalReads) {
  ScratchDir dir("jobs-detect");
  const auto f = learn_detection_fixture();
  const fs::path images = f / "people";
  const auto dataset = read_json(f / "split.json");
  // The user's COCO file: ids 700, 701, ... by file name, for the first three images.
  fs::create_directories(dir / "rgb");
  nlohmann::json coco = {{"images", nlohmann::json::array()}};
  for (int k = 0; k < 3; ++k) {
    const fs::path rgb = images / dataset["images"][k]["rgb"].get<std::string>();
    fs::copy_file(rgb, dir / "rgb" / rgb.filename());
    coco["images"].push_back({{"id", 700 + k}, {"file_name", "frames/" + rgb.filename().string()}});
  }
  write_json_atomic(dir / "coco.json", coco);
  deploy::DetectRequest r;
  register_torch_backend();
  r.model = tiny_detector();
  r.rgb = (dir / "rgb").string();
  r.coco = (dir / "coco.json").string();
  r.json = (dir / "dt.json").string();
  r.nms.score_threshold = 0.0001;
  r.threads = 1;
  std::ostringstream log;
  const auto report = deploy::run_detect(r, log);
  EXPECT_FALSE(report.single);
  ASSERT_EQ(report.images.size(), 3u);
  std::set<int> ids;
  for (const auto& im : report.images) ids.insert(im.id);
  EXPECT_EQ(ids, (std::set<int>{700, 701, 702}));
  // Without --depth on a depth model: said once, for the first image, and the rest counted.
  EXPECT_EQ(count_of(log.str(), "no --depth"), 1u) << log.str();
  EXPECT_NE(log.str().find("3 of 3 images had no depth"), std::string::npos) << log.str();
  EXPECT_EQ(report.without_depth, 3u);
  // The file names written back are the COCO file's own, folder included.
  for (const auto& im : report.images) EXPECT_EQ(im.file_name.rfind("frames/", 0), 0u) << im.file_name;
  // The results file is what read_coco_results reads back, detection for detection.
  const auto back = eval::read_coco_results(dir / "dt.json");
  EXPECT_EQ(back.size(), report.detections);
  const auto doc = read_json(dir / "dt.json");
  for (const auto& d : doc) {
    EXPECT_TRUE(ids.count(d["image_id"].get<int>()));
    EXPECT_EQ(d["category"], report.category_name(d["category_id"].get<std::int64_t>()));
    EXPECT_TRUE(d.contains("file_name"));
  }
  EXPECT_EQ(read_json(dir / "dt.images.json").size(), 3u);

  // An image the COCO file does not list is named, with the file that should list it.
  const fs::path stray = images / dataset["images"][5]["rgb"].get<std::string>();
  fs::copy_file(stray, dir / "rgb" / stray.filename());
  auto message = test::data_error_of([&] { deploy::run_detect(r, log); });
  EXPECT_NE(message.find(stray.filename().string()), std::string::npos) << message;
  EXPECT_NE(message.find("coco.json"), std::string::npos) << message;
}

// One image names the file it read (was "." and id 1), and takes its id from a --coco file.
TEST(Jobs, DetectOnOneImageNamesItAndTakesItsCocoId) {
  ScratchDir dir("jobs-detect-one");
  const auto f = learn_detection_fixture();
  const auto dataset = read_json(f / "split.json");
  const fs::path rgb = f / "people" / dataset["images"][0]["rgb"].get<std::string>();
  deploy::DetectRequest r;
  register_torch_backend();
  r.model = tiny_detector();
  r.rgb = rgb.string();
  r.json = (dir / "one.json").string();
  r.nms.score_threshold = 0.0001;
  r.threads = 1;
  std::ostringstream log;
  auto report = deploy::run_detect(r, log);
  ASSERT_TRUE(report.single);
  EXPECT_EQ(report.images[0].file_name, rgb.filename().string());
  auto doc = read_json(dir / "one.json");
  EXPECT_EQ(doc["image"]["file_name"], rgb.filename().string());
  EXPECT_EQ(doc["image"]["id"], 1);
  for (const auto& d : doc["detections"]) EXPECT_EQ(d["file_name"], rgb.filename().string());
  EXPECT_EQ(count_of(log.str(), "no --depth"), 1u) << log.str();
  EXPECT_EQ(log.str().find("images had no depth"), std::string::npos) << log.str();  // one image: nothing to count

  write_json_atomic(dir / "coco.json",
                    {{"images", {{{"id", 9001}, {"file_name", "shots/" + rgb.filename().string()}}}}});
  r.coco = (dir / "coco.json").string();
  report = deploy::run_detect(r, log);
  EXPECT_EQ(report.images[0].id, 9001);
  doc = read_json(dir / "one.json");
  EXPECT_EQ(doc["image"]["id"], 9001);
  EXPECT_EQ(doc["image"]["file_name"], "shots/" + rgb.filename().string());
}

TEST(Jobs, DetectNamesTheListLineAndTheDepthThatDoesNotFit) {
  ScratchDir dir("jobs-detect-bad");
  const auto f = learn_detection_fixture();
  const auto dataset = read_json(f / "split.json");
  const fs::path rgb = f / "people" / dataset["images"][0]["rgb"].get<std::string>();
  std::ofstream(dir / "list.txt") << rgb.string() << "\n\n" << rgb.string() << " a.png b.png\n";
  deploy::DetectRequest r;
  register_torch_backend();
  r.model = tiny_detector();
  r.list = (dir / "list.txt").string();
  std::ostringstream log;
  auto message = test::data_error_of([&] { deploy::run_detect(r, log); });
  EXPECT_NE(message.find("list.txt:3"), std::string::npos) << message;
  // A depth image of another size than the RGB: both sizes said.
  cv::imwrite((dir / "small.png").string(), cv::Mat(10, 10, CV_16UC1, cv::Scalar(1000)));
  r.list.clear();
  r.rgb = rgb.string();
  r.depth = (dir / "small.png").string();
  message = test::data_error_of([&] { deploy::run_detect(r, log); });
  EXPECT_NE(message.find("depth is 10x10"), std::string::npos) << message;
  // Neither --rgb nor --list.
  r.rgb.clear();
  EXPECT_NE(test::data_error_of([&] { deploy::run_detect(r, log); }).find("--rgb"), std::string::npos);
}

TEST(Jobs, EvalReportsItsSubsetsAndItsResultsRescoreTheSame) {
  ScratchDir dir("jobs-eval");
  const auto f = learn_detection_fixture();
  EvalRequest r;
  r.model = tiny_detector();
  r.data = (f / "split.json").string();
  r.split = "test";
  r.out = (dir / "m.json").string();
  r.results = (dir / "dt.json").string();
  r.threads = 1;
  std::ostringstream log;
  const auto report = run_eval(r, log);
  EXPECT_EQ(read_json(dir / "m.json"), report.json);
  EXPECT_EQ(report.json["data"], r.data);
  // The results, read back and scored against the same ground truth, give the same AP.
  const auto gt = eval::coco_ground_truth(annotations::select(annotations::read_dataset(f / "split.json"), "test", ""));
  const auto again = eval::CocoEvaluator(gt).evaluate(eval::read_coco_results(dir / "dt.json"));
  EXPECT_NEAR(again.stats[eval::AP], report.metrics.stats[eval::AP], 1e-9);
  // Every detection carries its image's file name.
  for (const auto& d : read_json(dir / "dt.json")) EXPECT_TRUE(d.contains("file_name"));
  EXPECT_EQ(log.str().find("warning: no --split"), std::string::npos) << log.str();
  EXPECT_FALSE(report.json.contains("selection"));
  // A split file without --split: scored whole, said loudly with the parts and their sizes, and
  // recorded in the metrics.
  r.split.clear();
  const auto whole = run_eval(r, log);
  EXPECT_NE(log.str().find("warning: no --split: scoring all"), std::string::npos) << log.str();
  EXPECT_NE(log.str().find("give --split test"), std::string::npos) << log.str();
  EXPECT_EQ(whole.json["selection"], "all parts (no --split)");
  r.split = "test";
  // --split on shards is refused before any work.
  r.data = (f / "test").string();
  EXPECT_NE(test::data_error_of([&] { run_eval(r, log); }).find("--split and --testset"), std::string::npos);
  r.split.clear();
  r.batch = 0;
  EXPECT_NE(test::data_error_of([&] { run_eval(r, log); }).find("--batch"), std::string::npos);
}

TEST(Jobs, PretrainEvalNamesADeviceThisMachineLacks) {
  ScratchDir dir("jobs-pretrain-eval");
  const auto run = dir / "run";
  const auto r0 = run_timclr(test::tiny_pretrain(run, {{"--max-steps", "2"}, {"--holdout", "0.3"}}));
  ASSERT_EQ(r0.status, 0) << r0.output;
  PretrainEvalRequest r;
  r.run = run;
  r.out = (dir / "scores.json").string();
  const auto report = run_pretrain_eval(r);
  EXPECT_GE(report.pairs, 2u);
  EXPECT_EQ(report.trained.size(), report.random.size());
  // The two matchers that learned nothing, on the same pairs (their scale).
  EXPECT_EQ(report.thumbnail.size(), report.trained.size());
  EXPECT_EQ(report.histogram.size(), report.trained.size());
  EXPECT_TRUE(report.json["scores"][0].contains("thumbnail_top1"));
  EXPECT_TRUE(report.json["scores"][0].contains("histogram_top1"));
  EXPECT_EQ(read_json(dir / "scores.json"), report.json);
  if (!torch::cuda::is_available()) {
    // It used to fall back to the CPU without a word.
    r.device = "cuda";
    EXPECT_NE(test::data_error_of([&] { run_pretrain_eval(r); }).find("--device cuda"), std::string::npos);
  }
  r.run = dir.path();  // not a run
  EXPECT_NE(test::data_error_of([&] { run_pretrain_eval(r); }).find("not a pretraining run"), std::string::npos);
  // --threads, as every other learner verb takes it (it was refused as an unrecognised option).
  r.run = run;
  r.device.clear();
  r.threads = -1;
  EXPECT_NE(test::data_error_of([&] { run_pretrain_eval(r); }).find("--threads -1"), std::string::npos);
  const auto cli = run_timclr("pretrain eval " + run.string() + " --threads 1");
  EXPECT_EQ(cli.status, 0) << cli.output;
  EXPECT_NE(cli.output.find("pair retrieval on"), std::string::npos) << cli.output;
  EXPECT_NE(cli.output.find("thumbnail  rgbd"), std::string::npos) << cli.output;
}

}  // namespace
}  // namespace timclr::learn
