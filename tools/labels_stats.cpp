// timclr labels stats: images, boxes per class, box sizes, per split and test set.
#include <iostream>

#include "libdata/annotations/operations/operations.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

int labels_stats(int argc, char** argv) {
  std::string in;
  po::options_description options("options");
  options.add_options()("dataset", po::value(&in)->required(), "unified dataset JSON");
  po::positional_options_description positional;
  positional.add("dataset", 1);
  auto parsed = parse(argc, argv, "timclr labels stats dataset.json", options, positional);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    std::cout << annotations::describe(annotations::read_dataset(in));
    return 0;
  });
}

}  // namespace timclr::cli
