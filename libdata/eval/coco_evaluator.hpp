#pragma once
// COCO box AP/AR with pycocotools' exact rules (COCOeval, iouType "bbox"), in memory: the
// detector calls it in-process, `timclr eval coco` feeds it from JSON (coco_results.hpp).
//
// The rules, as pycocotools applies them (schemas/source-formats.md):
// - Images are taken in ascending id order, categories in ascending id order.
// - Per image and category: ground truth is ignored when crowd or when its `area` field lies
//   outside the area range (borders inclusive: area 32^2 is both small and medium) and is
//   sorted non-ignored first (stable); detections are sorted by score, descending and stable
//   (ties keep their input order), and only the first 100 take part.
// - IoU of boxes; a crowd ground truth's union is the detection's own area (w*h).
// - For each IoU threshold 0.50:0.05:0.95 (numpy's linspace values), detections in score order
//   take the unmatched ground truth of highest IoU >= threshold (a later one on equal IoU),
//   never leaving a non-ignored match for an ignored one; crowds absorb any number. A
//   detection matched to ignored ground truth is ignored, and so is an unmatched one whose
//   area w*h is outside the area range.
// - maxDets 1/10/100 keep each image's first 1/10/100 detections; all images' detections are
//   merged in a stable score sort; precision tp/(tp+fp+eps) is made monotone from the right
//   and read at 101 recall points 0:0.01:1 by a left search (0 past the last recall); recall is
//   the final tp/npig. A category without non-ignored ground truth in an area range gets -1
//   there and is left out of the means; a mean over nothing is -1.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace timclr::eval {

// A COCO box: top-left corner and size, in image pixels.
struct CocoBox {
  double x = 0, y = 0, w = 0, h = 0;
};

struct CocoGroundTruth {
  std::int64_t id = 0;  // annotation id, unique and != 0 (pycocotools reads 0 as "unmatched")
  std::int64_t image_id = 0;
  std::int64_t category_id = 0;
  CocoBox box;
  double area = 0;  // the annotation's `area` field: it, not w*h, decides the area range
  bool crowd = false;
};

struct CocoDetection {
  std::int64_t image_id = 0;
  std::int64_t category_id = 0;
  CocoBox box;  // its area is w*h (pycocotools' loadRes)
  double score = 0;
};

struct CocoCategory {
  std::int64_t id = 0;
  std::string name;
};

// Everything the ground-truth file says that scoring needs.
struct CocoGroundTruthSet {
  std::vector<std::int64_t> image_ids;  // every image, with or without boxes
  std::vector<CocoCategory> categories;
  std::vector<CocoGroundTruth> annotations;
};

// The 12 numbers of pycocotools' summary, in its order.
enum CocoStat { AP, AP50, AP75, APs, APm, APl, AR1, AR10, AR100, ARs, ARm, ARl };
constexpr int kCocoStats = 12;
const char* coco_stat_name(int stat);  // "AP", "AP50", ..., "ARl"

struct CocoMetrics {
  static constexpr int T = 10, R = 101, A = 4, M = 3;  // IoU thresholds, recall points, areas, maxDets
  std::array<double, kCocoStats> stats{};
  std::vector<CocoCategory> categories;  // ascending id: the K axis
  std::size_t images = 0, detections = 0;
  // precision[t][r][k][a][m] and recall[t][k][a][m], flattened in that order; -1 = no ground truth.
  std::vector<double> precision, recall;

  double precision_at(int t, int r, std::size_t k, int a, int m) const;
  double recall_at(int t, std::size_t k, int a, int m) const;
  // One category's AP over IoU 0.50:0.95 (t < 0) or at threshold index t, area all, 100 dets; -1 if none.
  double category_ap(std::size_t k, int t = -1) const;
};

// IoU thresholds 0.50:0.05:0.95 exactly as numpy.linspace(.5, .95, 10) computes them, and the
// 101 recall points as numpy.linspace(0, 1, 101).
const std::array<double, CocoMetrics::T>& coco_iou_thresholds();
const std::array<double, CocoMetrics::R>& coco_recall_points();

class CocoEvaluator {
 public:
  // Checks the ground truth: unique image and category ids, annotation ids unique and != 0,
  // known image and category ids, finite boxes with w, h >= 0, finite area >= 0. DataError
  // naming the annotation's index otherwise.
  explicit CocoEvaluator(CocoGroundTruthSet gt);

  // Scores detections (any order; ties keep it). `images` restricts the evaluation to a subset
  // of the ground truth's images (pycocotools' params.imgIds: sorted, duplicates dropped);
  // empty = all images. Detections on other images are not counted. DataError naming the
  // detection's index for an unknown image or category, a non-finite or negative-size box or
  // a non-finite score, and for subset ids not in the ground truth.
  CocoMetrics evaluate(const std::vector<CocoDetection>& detections,
                       const std::vector<std::int64_t>& images = {}) const;

  const CocoGroundTruthSet& ground_truth() const { return gt_; }

 private:
  CocoGroundTruthSet gt_;
};

// Fills metrics.stats from its precision and recall as pycocotools' summarize does: the mean
// of the entries > -1 (numpy's pairwise sum) over the selected thresholds, recall points and
// categories; -1 when there are none.
void summarize(CocoMetrics& metrics);

// pycocotools' 12-line summary, byte for byte (" Average Precision  (AP) @[ IoU=0.50:0.95 | ...").
std::string coco_summary(const CocoMetrics& metrics);

}  // namespace timclr::eval
