// timclr eval coco: scores any detector's COCO results file against a COCO ground truth with
// pycocotools' rules, prints pycocotools' 12-line summary, optionally writes metrics JSON and
// a precision-recall PNG.
#include <iostream>
#include <set>
#include <sstream>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/eval/coco_results.hpp"
#include "libdata/eval/pr_plot.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

namespace {

std::vector<std::int64_t> parse_ids(const std::string& list) {
  std::vector<std::int64_t> ids;
  std::stringstream in(list);
  std::string item;
  while (std::getline(in, item, ',')) {
    std::size_t used = 0;
    long long v = 0;
    try {
      v = std::stoll(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size()) fail("--image-ids: '" + item + "' is not an integer image id");
    ids.push_back(v);
  }
  if (ids.empty()) fail("--image-ids: give at least one image id");
  return ids;
}

// Ground-truth images the results never mention count as misses (pycocotools does the same); a
// results file from a detector that ran on some of the images then scores far below what those
// images give. Says so, with the --image-ids that score only the images the results cover.
void note_images_without_detections(const eval::CocoGroundTruthSet& gt, const std::vector<eval::CocoDetection>& dt,
                                    const std::vector<std::int64_t>& subset, const std::string& dt_path) {
  std::set<std::int64_t> scored(subset.begin(), subset.end());
  if (scored.empty()) scored.insert(gt.image_ids.begin(), gt.image_ids.end());
  std::set<std::int64_t> with_boxes, covered;
  for (const auto& a : gt.annotations) with_boxes.insert(a.image_id);
  for (const auto& d : dt) covered.insert(d.image_id);
  std::size_t missing = 0, missing_with_boxes = 0;
  std::vector<std::int64_t> covered_scored;
  for (std::int64_t id : scored) {
    if (covered.count(id)) {
      covered_scored.push_back(id);
    } else {
      ++missing;
      missing_with_boxes += with_boxes.count(id);
    }
  }
  if (missing == 0) return;
  std::cerr << "note: " << missing << " of " << scored.size() << " ground-truth images have no detection in " << dt_path
            << " (" << missing_with_boxes << " of them with boxes): they count as misses, as in pycocotools.\n";
  if (covered_scored.empty() || !subset.empty()) return;
  std::string ids;
  for (std::size_t i = 0; i < covered_scored.size() && i < 20; ++i)
    ids += (i ? "," : "") + std::to_string(covered_scored[i]);
  if (covered_scored.size() <= 20)
    std::cerr << "      If the detector ran on only some images, score those with --image-ids " << ids << "\n";
  else
    std::cerr << "      If the detector ran on only some images, score those with --image-ids and the "
              << covered_scored.size() << " ids the results cover (the first 20: " << ids << ")\n";
}

}  // namespace

int eval_coco(int argc, char** argv) {
  std::string gt, dt, out, plot, iou_type = "bbox", image_ids;
  po::options_description options("options");
  options.add_options()("gt", po::value(&gt)->required(), "COCO ground-truth JSON")(
      "dt", po::value(&dt)->required(), "COCO results JSON: [{image_id, category_id, bbox, score}, ...]")(
      "out", po::value(&out), "write the metrics as JSON")("pr-plot", po::value(&plot),
                                                           "write the precision-recall plot as PNG")(
      "iou-type", po::value(&iou_type)->default_value("bbox"), "bbox (segm and keypoints are not supported)")(
      "image-ids", po::value(&image_ids), "evaluate only these images (comma-separated ids), as params.imgIds");
  auto parsed = parse(argc, argv, "timclr eval coco --gt gt.json --dt results.json [--out metrics.json]", options);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    if (iou_type != "bbox") fail("--iou-type " + iou_type + ": only bbox is supported");
    const eval::CocoGroundTruthSet truth = eval::read_coco_ground_truth(gt);
    const eval::CocoEvaluator evaluator(truth);
    const std::vector<eval::CocoDetection> detections = eval::read_coco_results(dt);
    const std::vector<std::int64_t> subset = image_ids.empty() ? std::vector<std::int64_t>{} : parse_ids(image_ids);
    eval::CocoMetrics metrics;
    try {
      metrics = evaluator.evaluate(detections, subset);
    } catch (const DataError& e) {
      fail({dt}, e.what());
    }
    std::cout << eval::coco_summary(metrics) << std::flush;
    note_images_without_detections(truth, detections, subset, dt);
    if (!out.empty()) write_json_atomic(out, eval::metrics_json(metrics));
    if (!plot.empty()) eval::write_precision_recall_png(plot, metrics, fs::path(dt).filename().string());
    return 0;
  });
}

}  // namespace timclr::cli
