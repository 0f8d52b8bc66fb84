// timclr eval --model RUN_DIR --data DET_SHARDS|dataset.json: a trained MYOLOv4 scored with COCO
// AP (pycocotools' rules, libdata/eval), per test set and per recorded image factor, with the
// precision-recall plot and the COCO results file.
#include <unistd.h>
#include <filesystem>
#include <iostream>
#include <map>
#include <set>

#include "libdata/annotations/dataset.hpp"
#include "libdata/annotations/operations/operations.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/progress.hpp"
#include "libdata/eval/coco_results.hpp"
#include "libdata/eval/pr_plot.hpp"
#include "libdata/shards/detection_shard_writer.hpp"
#include "liblearn/core/runtime.hpp"
#include "liblearn/finetune/detector_eval.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

namespace {

// The detections as a COCO results file: the dataset's own image and category ids (a COCO
// import keeps the source's), and with a dataset.json each image's file_name (the source's own,
// else its dataset-relative path).
nlohmann::json results_json(const std::vector<eval::CocoDetection>& dets, const annotations::Dataset* dataset) {
  std::map<std::int64_t, std::string> names;
  if (dataset != nullptr)
    for (const auto& im : dataset->images) names[im.id] = im.file_name.empty() ? im.rgb : im.file_name;
  nlohmann::json out = nlohmann::json::array();
  for (const auto& d : dets) {
    nlohmann::json j = {{"image_id", d.image_id},
                        {"category_id", d.category_id},
                        {"bbox", {d.box.x, d.box.y, d.box.w, d.box.h}},
                        {"score", d.score}};
    if (auto it = names.find(d.image_id); it != names.end()) j["file_name"] = it->second;
    out.push_back(std::move(j));
  }
  return out;
}

// A temporary folder removed when the scope ends.
struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() / ("timclr-eval-" + std::to_string(getpid()));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

}  // namespace

int eval_model(int argc, char** argv) {
  std::string model, data, split, testset, out, plot, results;
  int batch = 8, threads = 0;
  po::options_description options("options");
  options.add_options()("model", po::value(&model)->required(), "finetune run directory (timclr finetune --out)")(
      "data", po::value(&data)->required(),
      "detection shards, or a dataset.json (letterboxed here at the model's size)")(
      "split", po::value(&split), "with a dataset.json: only images tagged split:S (e.g. test)")(
      "testset", po::value(&testset), "with a dataset.json: only images tagged testset:T (e.g. TS2)")(
      "out", po::value(&out), "write the metrics as JSON")(
      "pr-plot", po::value(&plot), "write the precision-recall PNG")("results", po::value(&results),
                                                                     "write the detections as a COCO results JSON")(
      "batch", po::value(&batch)->default_value(8), "images per forward pass")(
      "threads", po::value(&threads)->default_value(0), "libtorch threads (0 = one per core)");
  auto parsed = parse(argc, argv,
                      "timclr eval --model RUN_DIR --data DET_SHARDS|dataset.json [--split test] [--testset TS2] "
                      "[--out metrics.json] [--pr-plot pr.png] [--results dt.json]",
                      options);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    if (batch < 1) fail("--batch must be at least 1");
    if (threads < 0 || threads > 1024) fail("--threads " + std::to_string(threads) + ": expected 0..1024");
    learn::set_threads(threads);
    const auto run = learn::load_detector_run(model, /*fold_bn=*/true);
    std::optional<TempDir> temp;
    fs::path shard_dir = data;
    std::optional<annotations::Dataset> dataset;
    if (!fs::is_directory(data)) {
      // A dataset: its selected images letterboxed to the model's side, scored against its own
      // ground truth (crowd flags and areas as recorded).
      dataset = annotations::read_dataset(data);
      if (!split.empty() || !testset.empty()) dataset = annotations::select(*dataset, split, testset);
      if (dataset->images.empty()) fail({data}, "no image selected (--split " + split + " --testset " + testset + ")");
      temp.emplace();
      annotations::DetectionShardOptions so;
      so.size = run.size;
      const auto summary = annotations::write_detection_shards(*dataset, temp->path, so);
      for (const auto& s : summary.skipped) std::cerr << "timclr eval: skipped " << s.file << ": " << s.reason << "\n";
      shard_dir = temp->path;
    } else if (!split.empty() || !testset.empty()) {
      fail("--split and --testset select images of a dataset.json; shards hold one split already");
    }
    const shards::DetectionShardReader reader(shard_dir);
    const auto gt = dataset ? eval::coco_ground_truth(*dataset) : learn::shard_ground_truth(reader);
    const eval::CocoEvaluator evaluator(gt);
    // Redrawn in place on a terminal; a log gets the one summary line.
    // Begun before the first batch, so that the final line's time and rate cover the work.
    Progress progress("timclr eval", reader.size(), "images");
    std::size_t shown = 0;
    const auto dets = learn::predict_shards(run, reader, learn::NmsConfig::evaluation(), batch,
                                            [&](std::size_t done, std::size_t total) {
                                              progress.advance(done - shown);
                                              shown = done;
                                              if (done == total) progress.finish();
                                            });
    progress.finish();
    auto metrics = evaluator.evaluate(dets);
    std::cout << eval::coco_summary(metrics);
    nlohmann::json report = eval::metrics_json(metrics);
    report["model"] = model;
    report["data"] = data;
    if (dataset) {
      // Per test set and per categorical image factor: the same detections on each subset of images.
      std::map<std::string, std::map<std::string, std::vector<std::int64_t>>> groups;
      for (const auto& im : dataset->images) {
        if (const auto ts = im.tag_value("testset"); !ts.empty()) groups["testset"][ts].push_back(im.id);
        for (const auto& [key, value] : im.factors)
          if (std::holds_alternative<std::string>(value))
            groups["factor:" + key][std::get<std::string>(value)].push_back(im.id);
      }
      nlohmann::json by = nlohmann::json::object();
      for (const auto& [key, values] : groups) {
        if (values.size() < 2 && key != "testset") continue;
        for (const auto& [value, ids] : values) {
          const auto m = evaluator.evaluate(dets, ids);
          by[key][value] = {{"images", ids.size()},
                            {"AP", m.stats[eval::AP]},
                            {"AP50", m.stats[eval::AP50]},
                            {"AP75", m.stats[eval::AP75]},
                            {"AR100", m.stats[eval::AR100]}};
          std::cout << key << "=" << value << " (" << ids.size() << " images): AP " << m.stats[eval::AP] << ", AP50 "
                    << m.stats[eval::AP50] << "\n";
        }
      }
      report["subsets"] = by;
    }
    if (!out.empty()) write_json_atomic(out, report);
    if (!plot.empty()) eval::write_precision_recall_png(plot, metrics, fs::path(model).filename().string());
    if (!results.empty()) write_json_atomic(results, results_json(dets, dataset ? &*dataset : nullptr));
    return 0;
  });
}

}  // namespace timclr::cli
