#include "tools/ntu_filter_options.hpp"

namespace timclr::cli {

void add_filter_options(po::options_description& options) {
  options.add_options()("setups", po::value<std::string>(), "setups, e.g. S001-S017 or 1,3,5")(
      "cameras", po::value<std::string>(), "cameras, e.g. C001,C003")("performers", po::value<std::string>(),
                                                                      "performers, e.g. P001-P040")(
      "replications", po::value<std::string>(), "replications, e.g. R001")("actions", po::value<std::string>(),
                                                                           "actions, e.g. A001-A060,A102")(
      "split", po::value<std::string>()->default_value("none"), "cross-subject | cross-view | cross-setup | none")(
      "part", po::value<std::string>()->default_value("train"), "train | test (with --split)")(
      "benchmark", po::value<std::string>()->default_value("ntu120"),
      "ntu60 | ntu120: split rules (ntu60 also keeps only NTU60 samples)");
}

ntu::SampleFilter filter_from(const po::variables_map& vm) {
  ntu::SampleFilter f;
  auto set = [&](const char* name, char letter, ntu::IdSet& out) {
    if (vm.count(name)) out = ntu::IdSet::parse(vm[name].as<std::string>(), letter);
  };
  set("setups", 'S', f.setups);
  set("cameras", 'C', f.cameras);
  set("performers", 'P', f.performers);
  set("replications", 'R', f.replications);
  set("actions", 'A', f.actions);
  f.split = ntu::parse_split(vm["split"].as<std::string>());
  f.part = ntu::parse_part(vm["part"].as<std::string>());
  f.benchmark = ntu::parse_benchmark(vm["benchmark"].as<std::string>());
  f.validate();
  return f;
}

}  // namespace timclr::cli
