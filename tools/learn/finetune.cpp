// timclr finetune: train MYOLOv4 on detection shards (the job: liblearn/finetune/finetune_job.hpp;
// `finetune anchors` and `finetune export` have files of their own).
#include "libdata/core/error.hpp"
#include "liblearn/finetune/detector_run.hpp"
#include "liblearn/finetune/finetune_job.hpp"
#include "tools/declared_options.hpp"
#include "tools/learn/launch_flags.hpp"

namespace timclr::cli {

int finetune(int argc, char** argv) {
  const std::string usage =
      "timclr finetune --data DET_SHARDS --out RUN_DIR [--init encoder.pt] [--val DET_SHARDS] [--epochs 26] "
      "[--lr 0.01] [--batch 8] [--nominal-batch 64] [--size 416] [--width 1.0] [--modality rgbd|rgb|depth] [--resume] "
      "[--config RUN_DIR/config.json]";
  return guarded([&] {
    nlohmann::json settings = earlier_settings(argc, argv);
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

}  // namespace timclr::cli
