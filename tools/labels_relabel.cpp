// timclr labels relabel: many-to-one, rename and drop classes through a map or a preset.
#include <filesystem>
#include <iostream>

#include "libdata/annotations/operations/operations.hpp"
#include "libdata/core/error.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

namespace {

bool is_preset(const std::string& name) {
  try {
    annotations::class_map_preset(name);
    return true;
  } catch (const DataError&) {
    return false;
  }
}

}  // namespace

int labels_relabel(int argc, char** argv) {
  namespace an = annotations;
  std::string in, map, preset, out;
  po::options_description options("options");
  options.add_options()("dataset", po::value(&in)->required(), "unified dataset JSON")(
      "map", po::value(&map),
      "class map JSON ({\"map\": {\"source\": \"target\" or null}}) or a preset name (a file of that name wins)")(
      "preset", po::value(&preset), "built-in map: ma-person, usar-body-parts")("out", po::value(&out)->required(),
                                                                                "dataset JSON to write");
  po::positional_options_description positional;
  positional.add("dataset", 1);
  auto parsed = parse(argc, argv, "timclr labels relabel dataset.json (--map map.json|PRESET | --preset P) --out OUT",
                      options, positional);
  if (parsed.exit) return parsed.status;
  if (map.empty() == preset.empty()) {
    std::cerr << "timclr: error: give exactly one of --map and --preset\n";
    return 2;
  }
  return guarded([&] {
    const an::Dataset d = an::read_dataset(in);
    // `--map ma-person` (the README's spelling) means the preset unless a file has that name.
    const bool map_is_preset = !map.empty() && !std::filesystem::exists(map) && is_preset(map);
    const an::Dataset r =
        an::relabel(d, !preset.empty() || map_is_preset ? an::class_map_preset(preset.empty() ? map : preset)
                                                        : an::read_class_map(map));
    if (map_is_preset) std::cout << "no file '" << map << "': using the built-in preset of that name\n";
    an::write_dataset(out, r);
    std::cout << "relabelled " << d.categories.size() << " classes into " << r.categories.size() << ", kept "
              << r.annotations.size() << " of " << d.annotations.size() << " boxes; wrote " << out << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
