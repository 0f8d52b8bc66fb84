// timclr finetune: train MYOLOv4 on detection shards (finetune_job.hpp), and its helpers
// `finetune anchors` (k-means anchors of a shard folder) and `finetune export` (the weights as a
// plain state dict).
#include <filesystem>
#include <iomanip>
#include <iostream>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/shards/detection_shard_reader.hpp"
#include "liblearn/detect/anchors.hpp"
#include "liblearn/finetune/detector_run.hpp"
#include "liblearn/finetune/finetune_job.hpp"
#include "tools/learn/declared_options.hpp"
#include "tools/learn/launch_flags.hpp"

namespace timclr::cli {

int finetune(int argc, char** argv) {
  const std::string usage =
      "timclr finetune --data DET_SHARDS --out RUN_DIR [--init encoder.pt] [--val DET_SHARDS] [--epochs 26] "
      "[--lr 0.01] [--batch 8] [--nominal-batch 64] [--size 416] [--width 1.0] [--modality rgbd|rgb|depth] [--resume] "
      "[--config RUN_DIR/config.json]";
  return guarded([&] {
    po::options_description first("first pass");
    first.add_options()("config", po::value<std::string>())("out", po::value<std::string>())("resume",
                                                                                             po::bool_switch());
    po::variables_map vm1;
    po::store(po::command_line_parser(argc, argv).options(first).allow_unregistered().run(), vm1);
    nlohmann::json settings = nlohmann::json::object();
    if (vm1.count("config")) {
      settings = read_json(vm1["config"].as<std::string>());
    } else if (vm1["resume"].as<bool>() && vm1.count("out")) {
      const auto saved = std::filesystem::path(vm1["out"].as<std::string>()) / "config.json";
      if (!std::filesystem::exists(saved))
        throw DataError(vm1["out"].as<std::string>() +
                        ": nothing to resume (no config.json, which a run directory holds from its start): check "
                        "--out, or start the run without --resume");
      settings = read_json(saved);
    }
    po::options_description options("options");
    add_declared(options, learn::finetune_options());
    options.add_options()("resume", po::bool_switch(), "continue the run in --out from its last checkpoint")(
        "config", po::value<std::string>(), "settings of an earlier run (RUN_DIR/config.json); flags given override")(
        "quiet", po::bool_switch(), "no progress line");
    options.add(launch_flags());
    auto parsed = parse(argc, argv, usage, options);
    if (parsed.exit) return parsed.status;
    const auto given = given_values(parsed.vm, learn::finetune_options());  // named: items() would dangle
    for (const auto& [k, v] : given.items()) settings[k] = v;
    for (const auto* key : {"learner", "categories", "input", "cache", "timclr-version"}) settings.erase(key);
    const learn::FinetuneRequest request{settings, parsed.vm["resume"].as<bool>(), parsed.vm["quiet"].as<bool>(),
                                         read_launch(parsed.vm)};
    print_run_summary("finetune", learn::run_finetune(request), "images", request.launch.rank);
    return 0;
  });
}

int finetune_anchors(int argc, char** argv) {
  po::options_description options("options");
  int size = 416;
  std::uint64_t seed = 0;
  options.add_options()("shards", po::value<std::string>()->required(), "detection shards (the training split)")(
      "size", po::value(&size)->default_value(416), "training side the anchors are for")(
      "seed", po::value(&seed)->default_value(0), "k-means++ seed");
  po::positional_options_description positional;
  positional.add("shards", 1);
  auto parsed = parse(argc, argv, "timclr finetune anchors DET_SHARDS [--size 416]", options, positional);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    const shards::DetectionShardReader reader(parsed.vm["shards"].as<std::string>());
    const auto sizes = learn::anchor_box_sizes(reader, size);
    const auto fit = learn::fit_anchors(sizes, 6, seed);
    std::cout << sizes.size() << " boxes, 6 anchors at " << size << " px (k-means, IoU distance, " << fit.iterations
              << " iterations), mean best IoU " << std::fixed << std::setprecision(3) << fit.mean_best_iou << "\n";
    std::cout << "--anchors " << learn::format_anchors(fit.anchors) << "\n";
    return 0;
  });
}

int finetune_export(int argc, char** argv) {
  po::options_description options("options");
  options.add_options()("run", po::value<std::string>()->required(), "finetune run directory")(
      "out", po::value<std::string>()->required(), "state dict file to write (e.g. detector.pt)");
  po::positional_options_description positional;
  positional.add("run", 1);
  auto parsed = parse(argc, argv, "timclr finetune export RUN_DIR --out detector.pt", options, positional);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    const auto run = learn::load_detector_run(parsed.vm["run"].as<std::string>());
    const auto dict = learn::detector_state_dict(run);
    learn::write_state_dict(parsed.vm["out"].as<std::string>(), dict);
    std::cout << "exported " << dict.tensors.size() << " tensors (EMA weights, "
              << run.config["modality"].get<std::string>() << ", " << run.category_ids.size() << " classes) to "
              << parsed.vm["out"].as<std::string>() << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
