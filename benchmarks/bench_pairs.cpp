// bench_pairs CACHE [PAIRS]: rewrites the first PAIRS pairs (default 64) of a pair cache with
// ShardWriter at deflate levels 0, 1, 3, 6 and 9 and prints bytes per pair, write speed and
// read-back speed for each: the measurement behind kDefaultDeflateLevel.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <vector>

#include <unistd.h>

#include "libdata/core/error.hpp"
#include "libdata/shards/shard_file.hpp"
#include "libdata/shards/shard_reader.hpp"
#include "libdata/shards/shard_writer.hpp"

namespace fs = std::filesystem;
using namespace timclr;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_pairs CACHE [PAIRS]\n");
    return 2;
  }
  try {
    const shards::ShardReader reader(argv[1]);
    const std::size_t n = std::min<std::size_t>(reader.size(), argc > 2 ? std::strtoul(argv[2], nullptr, 10) : 64);
    std::vector<shards::PairRecord> pairs;
    for (std::size_t i = 0; i < n; ++i) pairs.push_back(reader.read(i));
    if (pairs.empty()) throw DataError("the cache holds no pairs");
    const int h = pairs[0].rgb[0].rows, w = pairs[0].rgb[0].cols;
    const double raw = 2.0 * h * w * (3 + 2);
    std::printf("%zu pairs of %dx%d, %.0f raw bytes per pair\n", n, w, h, raw);
    std::printf("%6s %14s %8s %14s %14s\n", "level", "bytes/pair", "ratio", "write pairs/s", "read pairs/s");
    const fs::path scratch = fs::temp_directory_path() / ("bench_pairs-" + std::to_string(::getpid()) + ".h5");
    for (int level : {0, 1, 3, 6, 9}) {
      const auto t0 = Clock::now();
      {
        shards::BuildParameters geometry;
        geometry.height = h;
        geometry.width = w;
        geometry.deflate_level = level;
        shards::ShardWriter writer(scratch, geometry);
        for (const auto& p : pairs) writer.append(p);
        writer.finish();
      }
      const double write_s = std::chrono::duration<double>(Clock::now() - t0).count();
      const auto t1 = Clock::now();
      const shards::PairShardFile file(scratch);
      for (std::size_t i = 0; i < file.size(); ++i) file.read(i);
      const double read_s = std::chrono::duration<double>(Clock::now() - t1).count();
      const double bytes = static_cast<double>(fs::file_size(scratch)) / static_cast<double>(n);
      std::printf("%6d %14.0f %8.2f %14.1f %14.1f\n", level, bytes, raw / bytes, n / write_s, n / read_s);
      fs::remove(scratch);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_pairs: %s\n", e.what());
    return 1;
  }
  return 0;
}
