// timclr finetune export: a finetune run's EMA weights as a plain state dict.
#include <iostream>

#include "liblearn/finetune/detector_run.hpp"
#include "liblearn/io/state_dict.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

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
