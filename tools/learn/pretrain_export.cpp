// timclr pretrain export: the run's query encoder as a plain state dict (torch.load reads it).
#include <iostream>

#include "liblearn/pretrain/encoder_export.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

int pretrain_export(int argc, char** argv) {
  po::options_description options("options");
  options.add_options()("run", po::value<std::string>()->required(), "pretraining run directory")(
      "out", po::value<std::string>()->required(), "state dict file to write (e.g. encoder.pt)");
  po::positional_options_description positional;
  positional.add("run", 1);
  auto parsed = parse(argc, argv, "timclr pretrain export RUN_DIR --out encoder.pt", options, positional);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    const auto s = learn::export_encoder(parsed.vm["run"].as<std::string>(), parsed.vm["out"].as<std::string>());
    std::cout << "exported " << s.tensors << " tensors (" << s.metadata["learner"].get<std::string>() << ", width "
              << s.metadata["width"] << ", fusion at " << s.metadata["fuse-at"].get<std::string>() << ") to "
              << parsed.vm["out"].as<std::string>() << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
