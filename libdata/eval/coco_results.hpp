#pragma once
// The evaluator's ways in and out: a COCO ground-truth JSON, a COCO results JSON (a list of
// {image_id, category_id, bbox, score}, as pycocotools' loadRes reads it), the unified
// dataset, and the metrics JSON written by `timclr eval coco --out`.
#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "libdata/annotations/dataset.hpp"
#include "libdata/eval/coco_evaluator.hpp"

namespace timclr::eval {

// Reads images[].id, categories[].{id,name} and annotations[].{id, image_id, category_id,
// bbox, area, iscrowd (absent = 0)}. DataError naming the file and the entry (e.g.
// "gt.json: annotations[4].area: missing") for a missing or mistyped member; the id and box
// checks are CocoEvaluator's.
CocoGroundTruthSet read_coco_ground_truth(const std::filesystem::path& file);

// Reads a results list. Every entry needs an integer image_id and category_id, a bbox of 4
// finite numbers with w, h >= 0 and a finite score; anything else is a DataError naming the
// file and the entry's index ("dt.json: [17].score: missing"). NaN and Infinity, which
// Python's json writes, are reported as non-finite values rather than as a syntax error. An
// empty list is valid (no detections). Other members (id, area, segmentation) are ignored:
// as in loadRes, ids are the entries' positions and the area is w*h.
std::vector<CocoDetection> read_coco_results(const std::filesystem::path& file);

// What read_coco_results reads, as pycocotools' loadRes reads it: one {image_id, category_id,
// bbox, score} per detection, in order, plus "file_name" for an image id in `file_names` and
// "category" for a category id in `category_names` (both ignored by loadRes and by
// read_coco_results). write_coco_results writes it atomically.
nlohmann::json coco_results_json(const std::vector<CocoDetection>& detections,
                                 const std::map<std::int64_t, std::string>& file_names = {},
                                 const std::map<std::int64_t, std::string>& category_names = {});
void write_coco_results(const std::filesystem::path& file, const std::vector<CocoDetection>& detections,
                        const std::map<std::int64_t, std::string>& file_names = {},
                        const std::map<std::int64_t, std::string>& category_names = {});

// The ground truth of a unified dataset's images (all when `image_ids` is empty): the source's
// COCO area when it had one, else w*h, as the COCO exporter writes it; crowds as recorded.
CocoGroundTruthSet coco_ground_truth(const annotations::Dataset& dataset, const std::vector<int>& image_ids = {});

// {"stats": {"AP": ..., ...}, "pycocotools_stats": [12 numbers in summary order], "images",
// "detections", "categories": [{"id", "name", "AP", "AP50", "AP75", "AR100"}], "summary"}.
nlohmann::json metrics_json(const CocoMetrics& metrics);

}  // namespace timclr::eval
