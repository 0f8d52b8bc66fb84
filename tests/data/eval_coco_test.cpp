// CocoEvaluator on hand-built cases. Every expected number is worked out by hand from
// pycocotools' rules (libdata/eval/coco_evaluator.hpp); the comment above each says how.
// Precision is tp / (tp + fp + 2^-52) as in pycocotools, so "1" is 1 - 2e-16: compared to 1e-12.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "libdata/core/error.hpp"
#include "libdata/eval/coco_results.hpp"
#include "libdata/eval/pr_plot.hpp"
#include "support/test_support.hpp"

namespace timclr::eval {
namespace {

constexpr double kTol = 1e-12;

struct Case {
  CocoGroundTruthSet gt;
  std::vector<CocoDetection> dt;

  explicit Case(std::vector<std::int64_t> images, std::vector<std::int64_t> categories = {1}) {
    gt.image_ids = std::move(images);
    for (auto c : categories) gt.categories.push_back({c, "c" + std::to_string(c)});
  }
  // Ground truth with area = w*h unless given.
  Case& truth(std::int64_t image, CocoBox b, bool crowd = false, std::int64_t category = 1, double area = -1) {
    const auto id = static_cast<std::int64_t>(gt.annotations.size()) + 1;
    gt.annotations.push_back({id, image, category, b, area < 0 ? b.w * b.h : area, crowd});
    return *this;
  }
  Case& det(std::int64_t image, CocoBox b, double score, std::int64_t category = 1) {
    dt.push_back({image, category, b, score});
    return *this;
  }
  CocoMetrics run(const std::vector<std::int64_t>& subset = {}) const { return CocoEvaluator(gt).evaluate(dt, subset); }
};

void expect_stats(const CocoMetrics& m, const std::array<double, kCocoStats>& want) {
  for (int s = 0; s < kCocoStats; ++s) EXPECT_NEAR(m.stats[s], want[s], kTol) << coco_stat_name(s);
}

const CocoBox kMedium{0, 0, 50, 50};  // area 2500: medium

TEST(CocoEvaluator, PerfectDetectionsScoreOne) {
  // Every gt found at IoU 1: precision 1 at all 101 recall points and all thresholds.
  Case c({1, 2});
  c.truth(1, kMedium).truth(2, {10, 10, 40, 60}).det(1, kMedium, 0.9).det(2, {10, 10, 40, 60}, 0.3);
  expect_stats(c.run(), {1, 1, 1, -1, 1, -1, 1, 1, 1, -1, 1, -1});
}

TEST(CocoEvaluator, NoDetectionsScoreZero) {
  Case c({1, 2});
  c.truth(1, kMedium).truth(2, {0, 0, 10, 10});
  expect_stats(c.run(), {0, 0, 0, 0, 0, -1, 0, 0, 0, 0, 0, -1});
}

TEST(CocoEvaluator, DuplicateDetectionIsAFalsePositive) {
  // Sorted: d1 tp, d2 (duplicate of g1) fp, d3 tp. rc = .5 .5 1, pr = 1 .5 2/3 -> monotone 1 2/3 2/3.
  // Recall points 0..0.50 (51) read 1, 0.51..1 (50) read 2/3: AP = (51 + 50 * 2/3) / 101 = 253/303.
  Case c({1});
  c.truth(1, kMedium).truth(1, {100, 0, 50, 50});
  c.det(1, kMedium, 0.9).det(1, kMedium, 0.8).det(1, {100, 0, 50, 50}, 0.7);
  const double ap = 253.0 / 303.0;
  // AR1 keeps d1 only: recall 1/2.
  expect_stats(c.run(), {ap, ap, ap, -1, ap, -1, 0.5, 1, 1, -1, 1, -1});
}

TEST(CocoEvaluator, CrowdAbsorbsDetectionsWithTheDetectionAreaAsUnion) {
  // Crowd (0,0,100,100); g (200,200,50,50). d4 (90,0,20,20) 0.95: crowd IoU = 200/400 = 0.5, so at
  // IoU 0.50 it is absorbed (ignored) and at 0.55+ a false positive before d1's true positive:
  // pr = 0 .5 -> monotone .5 everywhere -> AP 0.5 there, 1 at 0.50; AP = (1 + 9 * .5) / 10.
  // d2, d3 inside the crowd (IoU 1 by the detection's area; 0.04, 0.09 by the usual union) are ignored.
  Case c({1});
  c.truth(1, {0, 0, 100, 100}, true).truth(1, {200, 200, 50, 50});
  c.det(1, {90, 0, 20, 20}, 0.95).det(1, {200, 200, 50, 50}, 0.9).det(1, {10, 10, 20, 20}, 0.8);
  c.det(1, {50, 50, 30, 30}, 0.7);
  // Medium: d4's area 400 is small, so unmatched it is ignored there: APm = 1. AR1 keeps d4 only: 0.
  expect_stats(c.run(), {0.55, 1, 0.5, -1, 1, -1, 0, 1, 1, -1, 1, -1});
}

TEST(CocoEvaluator, DetectionPrefersRealGroundTruthOverAnEquallyGoodCrowd) {
  // IoU 1 with both g (first, not ignored) and the crowd (ignored, sorted last): it keeps g.
  Case c({1});
  c.truth(1, {0, 0, 60, 60}, true).truth(1, kMedium).det(1, kMedium, 0.9);
  EXPECT_NEAR(c.run().stats[AP], 1, kTol);
}

TEST(CocoEvaluator, EqualIoUGoesToTheLaterGroundTruth) {
  // d1 (0,0,20,10) has IoU 0.5 with both g1 (0,0,10,10) and g2 (10,0,10,10): at 0.50 it takes g2,
  // leaving g1 to d2 -> 2 tp -> AP50 1 (taking g1 would give 51/101). At 0.55+ d1 is a false
  // positive before d2: pr 0 .5 -> 25.5/101.
  Case c({1});
  c.truth(1, {0, 0, 10, 10}).truth(1, {10, 0, 10, 10}).det(1, {0, 0, 20, 10}, 0.9).det(1, {0, 0, 10, 10}, 0.8);
  const CocoMetrics m = c.run();
  EXPECT_NEAR(m.stats[AP50], 1, kTol);
  EXPECT_NEAR(m.stats[AP75], 25.5 / 101, kTol);
  EXPECT_NEAR(m.stats[AP], (1 + 9 * 25.5 / 101) / 10, kTol);
}

TEST(CocoEvaluator, ThresholdsAreNumpysLinspaceValues) {
  EXPECT_EQ(coco_iou_thresholds()[0], 0.5);
  EXPECT_EQ(coco_iou_thresholds()[5], 0.75);
  EXPECT_EQ(coco_iou_thresholds()[9], 0.95);
  EXPECT_EQ(coco_recall_points()[50], 0.5);
  EXPECT_EQ(coco_recall_points()[100], 1.0);
}

TEST(CocoEvaluator, OnlyTheFirst100DetectionsPerImageCount) {
  // Category 1: 99 false positives (score .9) then the true one (.5) = 100th: pr 1/100 at full
  // recall -> AP 0.01. Category 2: 100 false positives first, the true one is cut: AP 0, AR 0.
  Case c({1}, {1, 2});
  c.truth(1, kMedium, false, 1).truth(1, kMedium, false, 2);
  for (int i = 0; i < 99; ++i) c.det(1, {200, 200, 10, 10}, 0.9, 1);
  c.det(1, kMedium, 0.5, 1);
  for (int i = 0; i < 40; ++i) c.det(1, {200, 200, 10, 10}, 0.1, 1);
  for (int i = 0; i < 100; ++i) c.det(1, {200, 200, 10, 10}, 0.9, 2);
  c.det(1, kMedium, 0.5, 2);
  const CocoMetrics m = c.run();
  EXPECT_NEAR(m.category_ap(0), 0.01, kTol);
  EXPECT_NEAR(m.category_ap(1), 0, kTol);
  // AR100 = (1 + 0) / 2; AR10 = 0 (the true one is 100th). Medium: the 10x10 false positives are
  // small and unmatched, so ignored there, but still take their places in the first 100:
  // category 1 scores 1, category 2 still 0. No small or large gt: -1.
  expect_stats(m, {0.005, 0.005, 0.005, -1, 0.5, -1, 0, 0, 0.5, -1, 0.5, -1});
}

TEST(CocoEvaluator, DetectionsOnImagesWithoutGroundTruthAreFalsePositives) {
  // Image 2 (no gt) has a .9 false positive before image 1's .5 true one: pr 0 .5 -> AP 0.5.
  Case c({1, 2});
  c.truth(1, kMedium).det(1, kMedium, 0.5).det(2, kMedium, 0.9);
  // AR1 takes each image's best: image 1's true positive -> 1.
  expect_stats(c.run(), {0.5, 0.5, 0.5, -1, 0.5, -1, 1, 1, 1, -1, 1, -1});
}

TEST(CocoEvaluator, CategoryWithoutGroundTruthIsLeftOutOfTheMean) {
  Case c({1}, {1, 2});
  c.truth(1, kMedium).det(1, kMedium, 0.9).det(1, {300, 300, 50, 50}, 0.95, 2);
  const CocoMetrics m = c.run();
  EXPECT_NEAR(m.stats[AP], 1, kTol);
  EXPECT_EQ(m.category_ap(1), -1);
}

TEST(CocoEvaluator, ScoreTiesKeepTheInputOrder) {
  // Two gt. A false positive and a true positive at the same score: FP first -> pr 0 .5 ->
  // .5 at recall 0..0.50 -> AP = 51 * .5 / 101; TP first -> pr 1 .5 -> AP = 51 / 101.
  const CocoBox fp{300, 300, 50, 50};
  Case a({1}), b({1});
  for (Case* c : {&a, &b}) c->truth(1, kMedium).truth(1, {100, 0, 50, 50});
  a.det(1, fp, 0.8).det(1, kMedium, 0.8);
  b.det(1, kMedium, 0.8).det(1, fp, 0.8);
  EXPECT_NEAR(a.run().stats[AP], 25.5 / 101, kTol);
  EXPECT_NEAR(b.run().stats[AP], 51.0 / 101, kTol);
}

TEST(CocoEvaluator, ScoreTiesAcrossImagesFollowAscendingImageIds) {
  // Image 3's true positive comes before image 5's false positive although 5 is listed and
  // detected first: pr 1 .5 at recall 1 1 -> AP 1 (5 first would give 0.5).
  Case c({5, 3});
  c.truth(3, kMedium).det(5, kMedium, 0.8).det(3, kMedium, 0.8);
  EXPECT_NEAR(c.run().stats[AP], 1, kTol);
}

TEST(CocoEvaluator, AreaRangeBordersBelongToBothRanges) {
  // 32x32 = 1024 is small and medium; 96x96 = 9216 is medium and large. Perfect detections: a
  // detection of the out-of-range box is matched to ignored gt and ignored, so each range scores 1.
  Case c({1});
  c.truth(1, {0, 0, 32, 32}).truth(1, {100, 100, 96, 96});
  c.det(1, {0, 0, 32, 32}, 0.9).det(1, {100, 100, 96, 96}, 0.8);
  expect_stats(c.run(), {1, 1, 1, 1, 1, 1, 0.5, 1, 1, 1, 1, 1});
}

TEST(CocoEvaluator, GroundTruthAreaFieldAndDetectionWidthTimesHeightDecideTheRange) {
  // g is 10x10 but says area 5000 (medium). d2 (unmatched, 10x10 = 100, .95) is a false positive in
  // "all" (pr 0 .5 -> AP .5) and ignored in "medium" (AP 1); no small gt: APs = -1.
  Case c({1});
  c.truth(1, {0, 0, 10, 10}, false, 1, 5000).det(1, {0, 0, 10, 10}, 0.9).det(1, {50, 50, 10, 10}, 0.95);
  const CocoMetrics m = c.run();
  EXPECT_NEAR(m.stats[AP], 0.5, kTol);
  EXPECT_NEAR(m.stats[APm], 1, kTol);
  EXPECT_EQ(m.stats[APs], -1);
}

TEST(CocoEvaluator, IoUOfExactlyOneHalfMatchesAtTheFirstThresholdOnly) {
  // (0,0,100,50) against (0,0,100,100): IoU 5000/10000 = 0.5 >= 0.50, < 0.55.
  Case c({1});
  c.truth(1, {0, 0, 100, 100}).det(1, {0, 0, 100, 50}, 0.9);
  const CocoMetrics m = c.run();
  EXPECT_NEAR(m.stats[AP50], 1, kTol);
  EXPECT_NEAR(m.stats[AP75], 0, kTol);
  EXPECT_NEAR(m.stats[AP], 0.1, kTol);
  EXPECT_NEAR(m.stats[AR100], 0.1, kTol);
}

TEST(CocoEvaluator, SubsetScoresOnlyItsImages) {
  // Image 2 alone holds the false positive: all images give 0.5 (as above), image 1 alone 1.
  Case c({1, 2});
  c.truth(1, kMedium).det(1, kMedium, 0.5).det(2, kMedium, 0.9);
  EXPECT_NEAR(c.run().stats[AP], 0.5, kTol);
  const CocoMetrics one = c.run({1, 1});
  EXPECT_NEAR(one.stats[AP], 1, kTol);
  EXPECT_EQ(one.images, 1u);
  EXPECT_EQ(one.detections, 1u);
  EXPECT_THROW(c.run({7}), DataError);
}

TEST(CocoEvaluator, SummaryHasPycocotoolsLines) {
  Case c({1});
  c.truth(1, kMedium).truth(1, {100, 0, 50, 50});
  c.det(1, kMedium, 0.9).det(1, kMedium, 0.8).det(1, {100, 0, 50, 50}, 0.7);
  const std::string want =
      " Average Precision  (AP) @[ IoU=0.50:0.95 | area=   all | maxDets=100 ] = 0.835\n"
      " Average Precision  (AP) @[ IoU=0.50      | area=   all | maxDets=100 ] = 0.835\n"
      " Average Precision  (AP) @[ IoU=0.75      | area=   all | maxDets=100 ] = 0.835\n"
      " Average Precision  (AP) @[ IoU=0.50:0.95 | area= small | maxDets=100 ] = -1.000\n"
      " Average Precision  (AP) @[ IoU=0.50:0.95 | area=medium | maxDets=100 ] = 0.835\n"
      " Average Precision  (AP) @[ IoU=0.50:0.95 | area= large | maxDets=100 ] = -1.000\n"
      " Average Recall     (AR) @[ IoU=0.50:0.95 | area=   all | maxDets=  1 ] = 0.500\n"
      " Average Recall     (AR) @[ IoU=0.50:0.95 | area=   all | maxDets= 10 ] = 1.000\n"
      " Average Recall     (AR) @[ IoU=0.50:0.95 | area=   all | maxDets=100 ] = 1.000\n"
      " Average Recall     (AR) @[ IoU=0.50:0.95 | area= small | maxDets=100 ] = -1.000\n"
      " Average Recall     (AR) @[ IoU=0.50:0.95 | area=medium | maxDets=100 ] = 1.000\n"
      " Average Recall     (AR) @[ IoU=0.50:0.95 | area= large | maxDets=100 ] = -1.000\n";
  EXPECT_EQ(coco_summary(c.run()), want);
}

TEST(CocoEvaluator, BadDetectionsNameTheirIndex) {
  Case c({1}, {1});
  c.truth(1, kMedium);
  const CocoEvaluator e(c.gt);
  auto message = [&](CocoDetection d) {
    try {
      e.evaluate({{1, 1, kMedium, 0.5}, d});
    } catch (const DataError& err) {
      return std::string(err.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({9, 1, kMedium, 0.5}).find("detections[1]: image_id 9"), std::string::npos);
  EXPECT_NE(message({1, 4, kMedium, 0.5}).find("detections[1]: category_id 4"), std::string::npos);
  EXPECT_NE(message({1, 1, {0, 0, -1, 5}, 0.5}).find("detections[1]: bbox"), std::string::npos);
  EXPECT_NE(message({1, 1, kMedium, std::nan("")}).find("detections[1]: score"), std::string::npos);
}

TEST(CocoEvaluator, BadGroundTruthIsRejected) {
  Case zero({1}), dup({1}), orphan({1});
  zero.truth(1, kMedium);
  zero.gt.annotations[0].id = 0;
  dup.truth(1, kMedium).truth(1, kMedium);
  dup.gt.annotations[1].id = 1;
  orphan.truth(2, kMedium);
  EXPECT_THROW(CocoEvaluator{zero.gt}, DataError);
  EXPECT_THROW(CocoEvaluator{dup.gt}, DataError);
  EXPECT_THROW(CocoEvaluator{orphan.gt}, DataError);
}

void write(const std::filesystem::path& p, const std::string& text) { std::ofstream(p) << text; }

std::string read_error(const std::filesystem::path& p) {
  try {
    read_coco_results(p);
  } catch (const DataError& e) {
    return e.what();
  }
  return "no error";
}

TEST(CocoResultsFile, BadEntriesAreNamedByIndex) {
  test::ScratchDir dir("coco-results");
  const std::string ok = R"({"image_id": 1, "category_id": 1, "bbox": [0, 0, 5, 5], "score": 0.5})";
  write(dir / "nan.json", "[" + ok + R"(, {"image_id": 1, "category_id": 1, "bbox": [0, NaN, 5, 5], "score": 1}])");
  write(dir / "noscore.json", "[" + ok + "," + ok + R"(, {"image_id": 1, "category_id": 1, "bbox": [0, 0, 5, 5]}])");
  write(dir / "nobox.json", R"([{"image_id": 1, "category_id": 1, "score": 0.5}])");
  write(dir / "negative.json", R"([{"image_id": 1, "category_id": 1, "bbox": [0, 0, -5, 5], "score": 0.5}])");
  write(dir / "dict.json", R"({"annotations": []})");
  EXPECT_NE(read_error(dir / "nan.json").find("[1].bbox[1]: must be a finite number"), std::string::npos);
  EXPECT_NE(read_error(dir / "noscore.json").find("[2].score: missing"), std::string::npos);
  EXPECT_NE(read_error(dir / "nobox.json").find("[0].bbox: missing"), std::string::npos);
  EXPECT_NE(read_error(dir / "negative.json").find("[0].bbox: width and height must be >= 0"), std::string::npos);
  EXPECT_NE(read_error(dir / "dict.json").find("must be a JSON list"), std::string::npos);
  write(dir / "empty.json", "[]");
  EXPECT_TRUE(read_coco_results(dir / "empty.json").empty());
}

TEST(CocoResultsFile, ResultsOnImagesOutsideTheGroundTruthFailInTheCli) {
  test::ScratchDir dir("coco-cli");
  write(dir / "gt.json", R"({"images": [{"id": 1}], "categories": [{"id": 1, "name": "person"}],
    "annotations": [{"id": 1, "image_id": 1, "category_id": 1, "bbox": [0, 0, 50, 50], "area": 2500, "iscrowd": 0}]})");
  write(dir / "dt.json", R"([{"image_id": 1, "category_id": 1, "bbox": [0, 0, 50, 50], "score": 0.9},
                             {"image_id": 2, "category_id": 1, "bbox": [0, 0, 50, 50], "score": 0.9}])");
  write(dir / "good.json", R"([{"image_id": 1, "category_id": 1, "bbox": [0, 0, 50, 50], "score": 0.9}])");
  const auto bad =
      test::run_timclr("eval coco --gt " + (dir / "gt.json").string() + " --dt " + (dir / "dt.json").string());
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find("detections[1]: image_id 2"), std::string::npos) << bad.output;
  const auto good =
      test::run_timclr("eval coco --gt " + (dir / "gt.json").string() + " --dt " + (dir / "good.json").string() +
                       " --out " + (dir / "m.json").string() + " --pr-plot " + (dir / "pr.png").string());
  EXPECT_EQ(good.status, 0) << good.output;
  EXPECT_NE(good.output.find("maxDets=100 ] = 1.000"), std::string::npos) << good.output;
  EXPECT_TRUE(std::filesystem::file_size(dir / "pr.png") > 1000);
  EXPECT_TRUE(std::filesystem::exists(dir / "m.json"));
}

TEST(CocoGroundTruth, FromTheUnifiedDatasetUsesWidthTimesHeight) {
  annotations::Dataset d;
  d.categories.push_back({});
  d.categories[0].id = 1;
  d.categories[0].name = "person";
  for (int i = 1; i <= 2; ++i) {
    annotations::Image im;
    im.id = i;
    d.images.push_back(im);
    annotations::Annotation a;
    a.id = i, a.image_id = i, a.category_id = 1, a.w = 10, a.h = 20, a.iscrowd = i == 2;
    d.annotations.push_back(a);
  }
  const CocoGroundTruthSet gt = coco_ground_truth(d, {2});
  ASSERT_EQ(gt.annotations.size(), 1u);
  EXPECT_EQ(gt.image_ids, std::vector<std::int64_t>{2});
  EXPECT_EQ(gt.annotations[0].area, 200);
  EXPECT_TRUE(gt.annotations[0].crowd);
}

TEST(CocoResultsFile, TheCliSaysWhichGroundTruthImagesHaveNoDetectionAndHowToScoreTheRest) {
  test::ScratchDir dir("coco-cli-missing");
  write(dir / "gt.json", R"({"images": [{"id": 7}, {"id": 8}, {"id": 9}], "categories": [{"id": 1, "name": "person"}],
    "annotations": [{"id": 1, "image_id": 7, "category_id": 1, "bbox": [0, 0, 50, 50], "area": 2500, "iscrowd": 0},
                    {"id": 2, "image_id": 8, "category_id": 1, "bbox": [0, 0, 50, 50], "area": 2500, "iscrowd": 0}]})");
  write(dir / "dt.json", R"([{"image_id": 7, "category_id": 1, "bbox": [0, 0, 50, 50], "score": 0.9}])");
  const std::string gt = (dir / "gt.json").string(), dt = (dir / "dt.json").string();
  auto r = test::run_timclr("eval coco --gt " + gt + " --dt " + dt);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("note: 2 of 3 ground-truth images have no detection in " + dt + " (1 of them with boxes)"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("score those with --image-ids 7"), std::string::npos) << r.output;
  // Scored on the images the results cover, nothing is missing and nothing is said.
  r = test::run_timclr("eval coco --gt " + gt + " --dt " + dt + " --image-ids 7");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output.find("note:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("maxDets=100 ] = 1.000"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace timclr::eval
