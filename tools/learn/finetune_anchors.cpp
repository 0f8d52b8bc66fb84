// timclr finetune anchors: k-means anchors (IoU distance) of a detection shard folder's boxes.
#include <iomanip>
#include <iostream>

#include "libdata/shards/detection_shard_reader.hpp"
#include "liblearn/detect/anchors.hpp"
#include "liblearn/finetune/detector_run.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

int finetune_anchors(int argc, char** argv) {
  po::options_description options("options");
  int size = 416;
  std::uint64_t seed = 0;
  options.add_options()("shards", po::value<std::string>()->required(), "detection shards (the training split)")(
      "size", po::value(&size)->default_value(416), "training side the anchors are for")(
      "seed", po::value(&seed)->default_value(0), "k-means++ seed");
  po::positional_options_description positional;
  positional.add("shards", 1);
  auto parsed = parse(argc, argv, "timclr finetune anchors DET_SHARDS [--size 416]", options, positional);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    const shards::DetectionShardReader reader(parsed.vm["shards"].as<std::string>());
    const auto sizes = learn::anchor_box_sizes(reader, size);
    const auto fit = learn::fit_anchors(sizes, 6, seed);
    std::cout << sizes.size() << " boxes, 6 anchors at " << size << " px (k-means, IoU distance, " << fit.iterations
              << " iterations), mean best IoU " << std::fixed << std::setprecision(3) << fit.mean_best_iou << "\n";
    std::cout << "--anchors " << learn::format_anchors(fit.anchors) << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
