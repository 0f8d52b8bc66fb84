// timclr shards verify: checksums, layout and counts of a pair cache or detection shards; exit 0 only if all check.
#include <iostream>

#include "libdata/shards/detection_shard_writer.hpp"
#include "libdata/shards/shard_reader.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

int shards_verify(int argc, char** argv) {
  po::options_description options("options");
  std::string cache;
  options.add_options()("cache", po::value(&cache)->required(), "pair cache directory (positional)");
  po::positional_options_description positional;
  positional.add("cache", 1);
  auto parsed = parse(argc, argv, "timclr shards verify CACHE", options, positional);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    if (shards::is_detection_shard_folder(cache)) {
      const auto report = shards::verify_detection_shards(cache);
      for (const auto& p : report.problems) std::cout << "problem: " << p << "\n";
      std::cout << cache << ": detection shards, " << report.shards << " shards, " << report.images << " images, "
                << report.boxes
                << " boxes: " << (report.ok() ? "ok" : std::to_string(report.problems.size()) + " problems") << "\n";
      return report.ok() ? 0 : 1;
    }
    const auto report = shards::verify_cache(cache);
    for (const auto& p : report.problems) std::cout << "problem: " << p << "\n";
    std::cout << cache << ": " << report.shards << " shards, " << report.pairs
              << " pairs: " << (report.ok() ? "ok" : std::to_string(report.problems.size()) + " problems") << "\n";
    return report.ok() ? 0 : 1;
  });
}

}  // namespace timclr::cli
