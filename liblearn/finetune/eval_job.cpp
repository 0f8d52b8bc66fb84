#include "liblearn/finetune/eval_job.hpp"

#include <unistd.h>

#include <map>
#include <optional>
#include <variant>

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

namespace timclr::learn {

namespace fs = std::filesystem;

namespace {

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

// Per test set and per categorical image factor: the ids of the images of each value.
std::map<std::string, std::map<std::string, std::vector<std::int64_t>>> subsets_of(const annotations::Dataset& d) {
  std::map<std::string, std::map<std::string, std::vector<std::int64_t>>> groups;
  for (const auto& im : d.images) {
    if (const auto ts = im.tag_value("testset"); !ts.empty()) groups["testset"][ts].push_back(im.id);
    for (const auto& [key, value] : im.factors)
      if (std::holds_alternative<std::string>(value))
        groups["factor:" + key][std::get<std::string>(value)].push_back(im.id);
  }
  return groups;
}

// The images of a dataset.json to score: --split / --testset, else all of them (said loudly
// when that mixes several split parts into the headline AP; `all_parts` set then).
annotations::Dataset select_images(const EvalRequest& r, std::ostream& log, bool& all_parts) {
  auto dataset = annotations::read_dataset(r.data);
  if (!r.split.empty() || !r.testset.empty()) {
    dataset = annotations::select(dataset, r.split, r.testset);
  } else {
    auto parts = annotations::count_splits(dataset).images;  // per split tag, "(none)", "all"
    parts.erase("all");
    all_parts = parts.size() > 1;
    std::string listed;
    for (const auto& [name, n] : parts) listed += (listed.empty() ? "" : ", ") + name + " (" + std::to_string(n) + ")";
    if (all_parts)
      log << "timclr eval: warning: no --split: scoring all " << dataset.images.size() << " images of " << r.data
          << ", every part included: " << listed << "; give --split " << (parts.count("test") ? "test" : "NAME")
          << " to score one part\n";
  }
  if (dataset.images.empty()) fail({r.data}, "no image selected (--split " + r.split + " --testset " + r.testset + ")");
  return dataset;
}

// The dataset's images as detection shards at the model's side, in `dir`.
void write_eval_shards(const annotations::Dataset& dataset, int size, const fs::path& dir, std::ostream& log) {
  shards::DetectionShardOptions so;
  so.size = size;
  const auto summary = shards::write_detection_shards(dataset, dir, so);
  if (summary.depth_resized)
    log << "timclr eval: note: " << summary.depth_resized << " depth images are not at their RGB's size and were "
        << "resized (nearest neighbour) onto the RGB grid, e.g. " << summary.depth_resized_example << "\n";
  for (const auto& s : summary.skipped) log << "timclr eval: skipped " << s.file << ": " << s.reason << "\n";
}

// AP per test set and per categorical factor of the dataset's images (a factor with one value
// only is left out), into the report and its JSON.
void add_subsets(EvalReport& report, const eval::CocoEvaluator& evaluator, const std::vector<eval::CocoDetection>& dets,
                 const annotations::Dataset& dataset) {
  for (const auto& [key, values] : subsets_of(dataset)) {
    if (values.size() < 2 && key != "testset") continue;
    for (const auto& [value, ids] : values) {
      const auto m = evaluator.evaluate(dets, ids);
      report.subsets.push_back(
          {key, value, ids.size(), m.stats[eval::AP], m.stats[eval::AP50], m.stats[eval::AP75], m.stats[eval::AR100]});
    }
  }
  nlohmann::json by = nlohmann::json::object();
  for (const auto& s : report.subsets)
    by[s.key][s.value] = {{"images", s.images}, {"AP", s.ap}, {"AP50", s.ap50}, {"AP75", s.ap75}, {"AR100", s.ar100}};
  report.json["subsets"] = by;
}

}  // namespace

EvalReport run_eval(const EvalRequest& r, std::ostream& log) {
  if (r.batch < 1) fail("--batch must be at least 1");
  set_threads(r.threads);
  const auto run = load_detector_run(r.model, /*fold_bn=*/true);
  std::optional<TempDir> temp;
  fs::path shard_dir = r.data;
  std::optional<annotations::Dataset> dataset;
  bool all_parts = false;  // a dataset with several split parts, scored whole
  if (!fs::is_directory(r.data)) {
    dataset = select_images(r, log, all_parts);
    temp.emplace();
    write_eval_shards(*dataset, run.size, temp->path, log);
    shard_dir = temp->path;
  } else if (!r.split.empty() || !r.testset.empty()) {
    fail("--split and --testset select images of a dataset.json; shards hold one split already");
  }
  const shards::DetectionShardReader reader(shard_dir);
  const auto gt = dataset ? eval::coco_ground_truth(*dataset) : shard_ground_truth(reader);
  const eval::CocoEvaluator evaluator(gt);
  // Redrawn in place on a terminal; a log gets the one summary line. Begun before the first
  // batch, so that the final line's time and rate cover the work.
  Progress progress("timclr eval", reader.size(), "images");
  std::size_t shown = 0;
  const auto dets =
      predict_shards(run, reader, NmsConfig::evaluation(), r.batch, [&](std::size_t done, std::size_t total) {
        progress.advance(done - shown);
        shown = done;
        if (done == total) progress.finish();
      });
  progress.finish();
  EvalReport report;
  report.metrics = evaluator.evaluate(dets);
  report.json = eval::metrics_json(report.metrics);
  report.json["model"] = r.model.string();
  report.json["data"] = r.data;
  if (all_parts) report.json["selection"] = "all parts (no --split)";
  std::map<std::int64_t, std::string> file_names;
  if (dataset) {
    add_subsets(report, evaluator, dets, *dataset);
    // The source's own file name (a COCO import keeps it), else the dataset-relative path.
    for (const auto& im : dataset->images) file_names[im.id] = im.file_name.empty() ? im.rgb : im.file_name;
  }
  if (!r.out.empty()) write_json_atomic(r.out, report.json);
  if (!r.plot.empty()) eval::write_precision_recall_png(r.plot, report.metrics, r.model.filename().string());
  if (!r.results.empty()) eval::write_coco_results(r.results, dets, file_names);
  return report;
}

}  // namespace timclr::learn
