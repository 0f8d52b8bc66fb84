// timclr labels shards: one split letterboxed into HDF5 detection shards + manifest.
#include <iostream>

#include "libdata/shards/detection_shard_writer.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

int labels_shards(int argc, char** argv) {
  namespace an = annotations;
  std::string in, out;
  shards::DetectionShardOptions o;
  po::options_description options("options");
  options.add_options()("dataset", po::value(&in)->required(), "unified dataset JSON")(
      "split", po::value(&o.split), "only images tagged split:S (default: all)")(
      "images", po::value(&o.images)->default_value(0),
      "a label budget: keep the first N images of one fixed order (0 = all); budgets of one --order-seed nest")(
      "order-seed", po::value(&o.order_seed)->default_value(0), "the key of that order (a hash of each RGB path)")(
      "size", po::value(&o.size)->default_value(416), "square side of the letterboxed images")(
      "images-per-shard", po::value(&o.images_per_shard)->default_value(512), "images per HDF5 file")(
      "deflate", po::value(&o.deflate)->default_value(1), "zlib level 0..9")("out", po::value(&out)->required(),
                                                                             "output folder");
  po::positional_options_description positional;
  positional.add("dataset", 1);
  auto parsed = parse(
      argc, argv, "timclr labels shards dataset.json --split train [--images N --order-seed S] --size 416 --out DIR",
      options, positional);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    const auto s = shards::write_detection_shards(an::read_dataset(in), out, o);
    std::cout << "wrote " << s.shards << " shards, " << s.images << " images, " << s.boxes << " boxes to " << out
              << "; skipped " << s.skipped.size() << " images\n";
    for (const auto& k : s.skipped) std::cout << "skipped: " << k.reason << "\n";
    if (s.depth_resized)
      std::cout << "note: " << s.depth_resized << " depth images are not at their RGB's size and were resized "
                << "(nearest neighbour) onto the RGB grid, e.g. " << s.depth_resized_example << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
