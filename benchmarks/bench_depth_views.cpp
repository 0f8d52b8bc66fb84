// How often an augmented view's depth crop holds no person pixel. NTU's masked depth (and
// `synth ntu`'s) is 0 outside the performers, so a RandomResizedCrop that misses them gives a
// depth view of zeros: nothing for L_RGB,D or L_D,RGB to match. Draws the views exactly as
// AugmentedBatchIterator does (same stream keys, same crop rule) over every pair of a cache.
//   bench_depth_views --cache DIR [--size 64] [--crop-min 0.08,0.2,0.3,0.5] [--epochs 2] [--seed 0]
// Prints one line per --crop-min: views, empty views and their fraction; asserts nothing.
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "libdata/augment/view_params.hpp"
#include "libdata/shards/shard_reader.hpp"

int main(int argc, char** argv) {
  using namespace timclr;
  std::string cache, crop_mins = "0.08,0.2,0.3,0.5";
  int size = 64, epochs = 2;
  std::uint64_t seed = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--cache")
      cache = v;
    else if (a == "--size")
      size = std::stoi(v);
    else if (a == "--crop-min")
      crop_mins = v;
    else if (a == "--epochs")
      epochs = std::stoi(v);
    else if (a == "--seed")
      seed = std::stoull(v);
    else {
      std::fprintf(stderr, "bench_depth_views: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  if (cache.empty()) {
    std::fprintf(stderr, "usage: bench_depth_views --cache DIR [--size 64] [--crop-min 0.08,0.2] [--epochs 2]\n");
    return 2;
  }
  shards::ShardReader reader(cache);
  std::vector<shards::PairRecord> pairs;
  std::size_t blank_frames = 0;
  for (std::size_t i = 0; i < reader.size(); ++i) {
    pairs.push_back(reader.read(i));
    for (int v = 0; v < 2; ++v) blank_frames += cv::countNonZero(pairs.back().depth[v]) == 0;
  }
  std::printf("%s: %zu pairs, %zu of %zu frames without any depth reading\n", cache.c_str(), pairs.size(), blank_frames,
              2 * pairs.size());
  std::stringstream list(crop_mins);
  for (std::string item; std::getline(list, item, ',');) {
    auto config = augment::AugmentConfig::for_mode("combined");
    config.size = size;
    config.crop_min = std::stod(item);
    std::size_t views = 0, empty = 0;
    for (int e = 0; e < epochs; ++e)
      for (std::size_t i = 0; i < pairs.size(); ++i)
        for (std::uint64_t v = 0; v < 2; ++v) {
          const auto& depth = pairs[i].depth[v];
          const auto p = augment::draw_view_params(config, {seed, static_cast<std::uint64_t>(e), i, v}, depth.size());
          ++views;
          empty += cv::countNonZero(depth(p.crop)) == 0;
        }
    std::printf("crop-min %-5s %zu views, %zu with no person pixel in the depth crop: %.1f %%\n", item.c_str(), views,
                empty, 100.0 * static_cast<double>(empty) / static_cast<double>(views));
  }
  return 0;
}
