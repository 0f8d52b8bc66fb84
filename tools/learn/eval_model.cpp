// timclr eval --model RUN_DIR --data DET_SHARDS|dataset.json: a trained MYOLOv4 scored with COCO
// AP (the job: liblearn/finetune/eval_job.hpp).
#include <iostream>

#include "libdata/core/error.hpp"
#include "libdata/eval/coco_evaluator.hpp"
#include "liblearn/finetune/eval_job.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

int eval_model(int argc, char** argv) {
  learn::EvalRequest r;
  std::string model;
  po::options_description options("options");
  options.add_options()("model", po::value(&model)->required(), "finetune run directory (timclr finetune --out)")(
      "data", po::value(&r.data)->required(),
      "detection shards, or a dataset.json (letterboxed here at the model's size)")(
      "split", po::value(&r.split), "with a dataset.json: only images tagged split:S (e.g. test)")(
      "testset", po::value(&r.testset), "with a dataset.json: only images tagged testset:T (e.g. TS2)")(
      "out", po::value(&r.out), "write the metrics as JSON")(
      "pr-plot", po::value(&r.plot), "write the precision-recall PNG")("results", po::value(&r.results),
                                                                       "write the detections as a COCO results JSON")(
      "batch", po::value(&r.batch)->default_value(8), "images per forward pass")(
      "threads", po::value(&r.threads)->default_value(0), "libtorch threads (0 = one per core)");
  auto parsed = parse(argc, argv,
                      "timclr eval --model RUN_DIR --data DET_SHARDS|dataset.json [--split test] [--testset TS2] "
                      "[--out metrics.json] [--pr-plot pr.png] [--results dt.json]",
                      options);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    if (r.threads < 0 || r.threads > 1024) fail("--threads " + std::to_string(r.threads) + ": expected 0..1024");
    r.model = model;
    const auto report = learn::run_eval(r, std::cerr);
    std::cout << eval::coco_summary(report.metrics);
    for (const auto& s : report.subsets)
      std::cout << s.key << "=" << s.value << " (" << s.images << " images): AP " << s.ap << ", AP50 " << s.ap50
                << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
