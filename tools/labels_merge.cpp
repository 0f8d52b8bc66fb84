// timclr labels merge: several unified datasets → one.
#include <iostream>

#include "libdata/annotations/operations/operations.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

int labels_merge(int argc, char** argv) {
  namespace an = annotations;
  std::vector<std::string> inputs;
  std::string out, name;
  po::options_description options("options");
  options.add_options()("datasets", po::value(&inputs)->multitoken()->required(), "dataset JSON files")(
      "name", po::value(&name)->default_value("merged"), "name of the merged dataset")(
      "out", po::value(&out)->required(), "dataset JSON to write");
  po::positional_options_description positional;
  positional.add("datasets", -1);
  auto parsed = parse(argc, argv, "timclr labels merge A.json B.json ... --out OUT", options, positional);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    std::vector<an::Dataset> ds;
    ds.reserve(inputs.size());
    for (const auto& i : inputs) ds.push_back(an::read_dataset(i));
    const an::Dataset m = an::merge(ds, name);
    an::write_dataset(out, m);
    std::cout << "merged " << ds.size() << " datasets: " << m.images.size() << " images, " << m.annotations.size()
              << " boxes, " << m.categories.size() << " classes; wrote " << out << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
