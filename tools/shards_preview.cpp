// timclr shards preview: a contact sheet PNG of a pair cache (both frames, colour-mapped depth,
// and the two augmented views of each pair).
#include <iostream>

#include "libdata/core/error.hpp"
#include "libdata/shards/preview.hpp"
#include "libdata/shards/shard_reader.hpp"
#include "tools/cli.hpp"
#include "tools/declared_options.hpp"

namespace timclr::cli {

int shards_preview(int argc, char** argv) {
  po::options_description options("options");
  options.add_options()("cache", po::value<std::string>()->required(), "pair cache directory")(
      "out", po::value<std::string>()->required(), "PNG to write")("pairs", po::value<std::size_t>()->default_value(8),
                                                                   "rows: pairs spread evenly over the cache")(
      "seed", po::value<std::uint64_t>(), "augmentation seed (default: the cache's build seed)")(
      "epoch", po::value<std::uint64_t>()->default_value(0), "epoch whose augmentation to show")(
      "mode", po::value<std::string>(), "combined | augment-only | natural-only (default: the cache's mode)")(
      "cell-height", po::value<int>()->default_value(160), "height of every image on the sheet")(
      "depth-near", po::value<float>()->default_value(500), "depth colour range start (mm)")(
      "depth-far", po::value<float>()->default_value(4500), "depth colour range end (mm)");
  // --size, --crop-min: the view recipe's own declarations, as timclr pretrain has them.
  const auto view_options = declarations(augment::AugmentConfig::settings());
  add_declared(options, view_options);
  po::positional_options_description positional;
  positional.add("cache", 1);
  auto parsed =
      parse(argc, argv, "timclr shards preview CACHE --out preview.png [--pairs 8] [--seed S]", options, positional);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    const auto& vm = parsed.vm;
    const shards::ShardReader reader(vm["cache"].as<std::string>());
    const auto& build = reader.manifest().parameters;
    shards::PreviewConfig config;
    config.augment = vm.count("mode") ? augment::AugmentConfig::for_mode(vm["mode"].as<std::string>())
                                      : augment::AugmentConfig::for_mode(build.plan.mode);
    apply_settings(config.augment, augment::AugmentConfig::settings(),
                   declared_values(vm, view_options, "timclr shards preview"));
    config.pairs = vm["pairs"].as<std::size_t>();
    config.seed = vm.count("seed") ? vm["seed"].as<std::uint64_t>() : build.plan.seed;
    config.epoch = vm["epoch"].as<std::uint64_t>();
    config.cell_height = vm["cell-height"].as<int>();
    config.depth_near_mm = vm["depth-near"].as<float>();
    config.depth_far_mm = vm["depth-far"].as<float>();
    if (config.cell_height < 16) fail("--cell-height must be at least 16 pixels");
    if (!(config.depth_far_mm > config.depth_near_mm)) fail("--depth-far must be larger than --depth-near");
    const auto out = vm["out"].as<std::string>();
    const std::size_t rows = shards::write_contact_sheet(reader, config, out);
    std::cout << "wrote " << out << ": " << rows << " pairs of " << reader.size() << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
