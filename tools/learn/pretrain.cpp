// timclr pretrain: train a contrastive learner on a pair-shard cache (or list the learners).
#include <iostream>

#include "libdata/core/error.hpp"
#include "liblearn/pretrain/pretrain_job.hpp"
#include "tools/declared_options.hpp"
#include "tools/learn/launch_flags.hpp"

namespace timclr::cli {

namespace {

void list_learners(std::ostream& out) {
  for (const auto& l : learn::learners()) {
    out << l.name << ": " << l.summary << "\n";
    for (const auto& d : l.options)
      out << "    --" << d.name << " (default " << (d.value.is_string() ? d.value.get<std::string>() : d.value.dump())
          << ")  " << d.help << "\n";
  }
  out << "(the MYOLOv4 detector, stage 2, is trained by timclr finetune: its options in timclr finetune --help)\n";
}

}  // namespace

int pretrain(int argc, char** argv) {
  const std::string usage =
      "timclr pretrain --learner NAME --shards CACHE --out RUN_DIR [--epochs N] [--batch B] [--size S] [--pairs MODE] "
      "[--optimizer auto|lars|adamw|sgd] [--lr LR] [--wd WD] [--warmup-epochs E] [--width W] [--threads T] [--seed S] "
      "[--resume] [--config RUN_DIR/config.json] [learner options]\n       timclr pretrain --list-learners";
  return guarded([&] {
    // Pass 1: which learner (its options join the parser) and which config file.
    po::options_description first("first pass");
    first.add_options()("learner", po::value<std::string>());
    po::variables_map vm1;
    po::store(po::command_line_parser(argc, argv).options(first).allow_unregistered().run(), vm1);
    const nlohmann::json base = earlier_settings(argc, argv);
    std::string learner = base.value("learner", std::string("timclr"));
    if (vm1.count("learner")) learner = vm1["learner"].as<std::string>();
    if (learner == "myolov4")
      throw DataError("myolov4 is the detector (stage 2): timclr finetune trains it, not timclr pretrain");
    const auto& info = learn::find_learner(learner);

    po::options_description runner("run options");
    add_declared(runner, learn::pretrain_options());
    runner.add_options()("resume", po::bool_switch(), "continue the run in --out from its last checkpoint")(
        "config", po::value<std::string>(), "settings of an earlier run (RUN_DIR/config.json); flags given override")(
        "quiet", po::bool_switch(), "no progress line")("list-learners", po::bool_switch(),
                                                        "list the learners with their options and defaults");
    po::options_description learner_options("options of learner '" + info.name + "'");
    add_declared(learner_options, info.options);
    po::options_description all;
    all.add(runner).add(learner_options).add(launch_flags());
    auto parsed = parse(argc, argv, usage, all);
    if (parsed.exit) return parsed.status;
    if (parsed.vm["list-learners"].as<bool>()) {
      list_learners(std::cout);
      return 0;
    }
    nlohmann::json settings = base;
    const auto given = given_values(parsed.vm, learn::pretrain_options());  // named: items() would dangle
    for (const auto& [k, v] : given.items()) settings[k] = v;
    settings["learner"] = learner;
    if (vm1.count("learner") && base.value("learner", learner) != learner) settings.erase("learner-options");
    auto lopts = settings.value("learner-options", nlohmann::json::object());
    const auto given_learner = given_values(parsed.vm, info.options);
    for (const auto& [k, v] : given_learner.items()) lopts[k] = v;
    settings["learner-options"] = lopts;
    for (const auto* key : {"cache", "timclr-version"}) settings.erase(key);

    learn::PretrainRequest request{settings, parsed.vm["resume"].as<bool>(), parsed.vm["quiet"].as<bool>(),
                                   read_launch(parsed.vm)};
    print_run_summary("pretrain", learn::run_pretrain(request), "pairs", request.launch.rank);
    return 0;
  });
}

}  // namespace timclr::cli
