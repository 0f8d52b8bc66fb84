// timclr labels relabel: many-to-one, rename and drop classes through a map or a preset.
#include <iostream>

#include "libdata/annotations/operations.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

int labels_relabel(int argc, char** argv) {
  namespace an = annotations;
  std::string in, map, preset, out;
  po::options_description options("options");
  options.add_options()("dataset", po::value(&in)->required(), "unified dataset JSON")(
      "map", po::value(&map), "class map JSON: {\"map\": {\"source\": \"target\" or null}}")(
      "preset", po::value(&preset), "built-in map: ma-person, usar-body-parts")("out", po::value(&out)->required(),
                                                                                "dataset JSON to write");
  po::positional_options_description positional;
  positional.add("dataset", 1);
  auto parsed = parse(argc, argv, "timclr labels relabel dataset.json (--map map.json | --preset P) --out OUT", options,
                      positional);
  if (parsed.exit) return parsed.status;
  if (map.empty() == preset.empty()) {
    std::cerr << "timclr: error: give exactly one of --map and --preset\n";
    return 2;
  }
  return guarded([&] {
    const an::Dataset d = an::read_dataset(in);
    const an::Dataset r = an::relabel(d, map.empty() ? an::class_map_preset(preset) : an::read_class_map(map));
    an::write_dataset(out, r);
    std::cout << "relabelled " << d.categories.size() << " classes into " << r.categories.size() << ", kept "
              << r.annotations.size() << " of " << d.annotations.size() << " boxes; wrote " << out << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
