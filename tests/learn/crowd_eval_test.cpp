// COCO crowds end to end: a COCO set with crowd regions and area fields unlike w*h, imported and
// written to detection shards, scores with `eval --model`'s ground truth (shard_ground_truth)
// exactly as pycocotools' rules score the same detections against the original COCO JSON.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "libdata/annotations/formats/importer.hpp"
#include "libdata/eval/coco_evaluator.hpp"
#include "libdata/eval/coco_results.hpp"
#include "libdata/shards/detection_shard_reader.hpp"
#include "libdata/shards/detection_shard_writer.hpp"
#include "liblearn/finetune/detector_eval.hpp"
#include "support/test_support.hpp"

namespace timclr::learn {
namespace {

using test::ScratchDir;

struct CrowdSet {
  std::filesystem::path json;
  std::vector<eval::CocoDetection> detections;  // in the original file's image ids
  std::map<std::string, std::int64_t> id_of;    // file_name -> original image id
};

// 12 square 64 px images (letterbox scale 1 at size 64: shard boxes are the source's floats),
// ids that are not 1..N, two people each, every third image with a crowd region holding four
// detections; areas of some boxes unlike w*h so that they change COCO area range.
CrowdSet write_crowd_set(const std::filesystem::path& root) {
  std::filesystem::create_directories(root / "images");
  std::filesystem::create_directories(root / "depth");
  nlohmann::json images = nlohmann::json::array(), anns = nlohmann::json::array();
  CrowdSet set;
  std::int64_t ann_id = 1;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> jitter(-2.0, 2.0), score(0.05, 0.99);
  for (int i = 0; i < 12; ++i) {
    const std::int64_t id = 1000 + 7 * i;
    const std::string name = "im" + std::to_string(i) + ".png";
    cv::imwrite((root / "images" / name).string(), cv::Mat(64, 64, CV_8UC3, cv::Scalar(90, 90, 90)));
    cv::imwrite((root / "depth" / name).string(), cv::Mat(64, 64, CV_16UC1, cv::Scalar(2000)));
    images.push_back({{"id", id}, {"file_name", name}, {"width", 64}, {"height", 64}});
    set.id_of[name] = id;
    const double boxes[2][4] = {{4.0 + i % 3, 6, 20, 30}, {34, 10.0 + i % 4, 26, 40}};
    for (int k = 0; k < 2; ++k) {
      const auto& b = boxes[k];
      const double area = (i + k) % 4 == 0 ? 0.4 * b[2] * b[3] : b[2] * b[3];  // 0.4: small instead of medium
      anns.push_back({{"id", ann_id++},
                      {"image_id", id},
                      {"category_id", 1},
                      {"bbox", {b[0], b[1], b[2], b[3]}},
                      {"area", area},
                      {"iscrowd", 0}});
      if ((i + k) % 5 != 4)  // most people found, some missed
        set.detections.push_back({id, 1, {b[0] + jitter(rng), b[1] + jitter(rng), b[2], b[3]}, score(rng)});
    }
    if (i % 3 == 0) {
      anns.push_back({{"id", ann_id++},
                      {"image_id", id},
                      {"category_id", 1},
                      {"bbox", {0, 44, 64, 20}},
                      {"area", 900.0},
                      {"iscrowd", 1}});
      for (int k = 0; k < 4; ++k)  // detections of single people inside the crowd
        set.detections.push_back({id, 1, {2.0 + 15 * k, 46, 12, 16}, score(rng)});
    }
    set.detections.push_back({id, 1, {50, 50, 10, 10}, score(rng) * 0.5});  // a false positive
  }
  set.json = root / "annotations.json";
  std::ofstream(set.json) << nlohmann::json{{"images", images},
                                            {"annotations", anns},
                                            {"categories", {{{"id", 1}, {"name", "person"}}}}}
                                 .dump();
  return set;
}

TEST(CrowdEval, ShardsScoreCrowdsAndAreasAsPycocotoolsScoresTheOriginalJson) {
  ScratchDir dir("crowd-eval");
  const auto set = write_crowd_set(dir / "coco");
  annotations::ImportOptions io;
  io.root = dir / "coco";
  const auto imported = annotations::import_coco(io);
  shards::DetectionShardOptions so;
  so.size = 64;
  shards::write_detection_shards(imported.dataset, dir / "shards", so);
  const shards::DetectionShardReader reader(dir / "shards");

  // The shard records carry the flags and areas.
  std::size_t crowds = 0;
  for (std::size_t i = 0; i < reader.size(); ++i)
    for (auto c : reader.read_labels(i).crowd) crowds += c;
  EXPECT_EQ(crowds, 4u);

  // The same detections in the dataset's ids (import may renumber; file names tie them).
  std::map<std::int64_t, std::int64_t> to_dataset;
  for (const auto& im : imported.dataset.images) to_dataset[set.id_of.at(im.rgb.substr(im.rgb.rfind('/') + 1))] = im.id;
  auto in_dataset_ids = set.detections;
  for (auto& d : in_dataset_ids) d.image_id = to_dataset.at(d.image_id);

  const auto reference = eval::CocoEvaluator(eval::read_coco_ground_truth(set.json)).evaluate(set.detections);
  const auto from_shards = eval::CocoEvaluator(shard_ground_truth(reader)).evaluate(in_dataset_ids);
  for (std::size_t k = 0; k < reference.stats.size(); ++k)
    EXPECT_NEAR(from_shards.stats[k], reference.stats[k], 1e-9) << "stat " << k;

  // The test has teeth: scoring the crowds as people and w*h as area changes the numbers.
  auto blind = eval::read_coco_ground_truth(set.json);
  for (auto& g : blind.annotations) g.crowd = false, g.area = g.box.w * g.box.h;
  const auto crowd_blind = eval::CocoEvaluator(blind).evaluate(set.detections);
  EXPECT_GT(std::abs(crowd_blind.stats[eval::AP] - reference.stats[eval::AP]), 0.01);
  EXPECT_GT(std::abs(crowd_blind.stats[eval::APs] - reference.stats[eval::APs]), 0.01);
}

}  // namespace
}  // namespace timclr::learn
