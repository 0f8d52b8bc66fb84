#pragma once
// `timclr eval --model`: a trained MYOLOv4 scored with COCO AP (pycocotools' rules, libdata/eval)
// on detection shards or on a dataset.json (its selected images letterboxed to the model's side
// in a temporary folder, scored against the dataset's own ground truth: crowds and areas as
// recorded), with AP per test set and per categorical image factor of a dataset.json.
// Writes, where asked: the metrics JSON (eval::metrics_json + model, data, subsets), the
// precision-recall PNG, and the detections as COCO results (eval::write_coco_results, with
// each image's file_name for a dataset.json).
#include <cstdint>
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "libdata/eval/coco_evaluator.hpp"

namespace timclr::learn {

struct EvalRequest {
  std::filesystem::path model;     // a finetune run directory
  std::string data;                // detection shards, or a dataset.json
  std::string split, testset;      // with a dataset.json: only images tagged split:S / testset:T
  std::string out, plot, results;  // where to write the metrics, the PR plot, the detections
  int batch = 8;
  int threads = 0;
};

// AP of one subset of the images (a test set, or one value of an image factor).
struct EvalSubset {
  std::string key, value;  // "testset" or "factor:<name>", and its value
  std::size_t images = 0;
  double ap = 0, ap50 = 0, ap75 = 0, ar100 = 0;
};

struct EvalReport {
  eval::CocoMetrics metrics;
  std::vector<EvalSubset> subsets;
  nlohmann::json json;  // what --out writes
};

// DataError for a model that is not a finetune run, data that are neither shards nor a dataset,
// --split / --testset on shards, a selection without images, --batch below 1. Images a dataset
// cannot letterbox are skipped with a line on `log`; progress goes to `log` as well.
EvalReport run_eval(const EvalRequest& request, std::ostream& log);

}  // namespace timclr::learn
