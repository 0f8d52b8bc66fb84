// timclr shards inspect: a summary table of a pair cache (shards, pairs, bytes, parameters, defects).
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>

#include "libdata/shards/manifest.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {
namespace {

std::string row(const std::string& file, std::int64_t pairs, std::uintmax_t bytes, const std::string& samples) {
  char line[256];
  std::snprintf(line, sizeof line, "%-36s %8lld %14llu %12.0f  %s\n", file.c_str(), static_cast<long long>(pairs),
                static_cast<unsigned long long>(bytes), pairs ? static_cast<double>(bytes) / pairs : 0.0,
                samples.c_str());
  return line;
}

}  // namespace

int shards_inspect(int argc, char** argv) {
  po::options_description options("options");
  std::string cache;
  options.add_options()("cache", po::value(&cache)->required(), "pair cache directory (positional)")(
      "all-shards", "one line per shard (default: the first 10 and the totals)");
  po::positional_options_description positional;
  positional.add("cache", 1);
  auto parsed = parse(argc, argv, "timclr shards inspect CACHE [--all-shards]", options, positional);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    const auto m = shards::Manifest::load(cache);
    std::cout << "cache " << cache << (m.complete ? "" : " (build not complete)") << "\n\n";
    char header[128];
    std::snprintf(header, sizeof header, "%-36s %8s %14s %12s  %s\n", "shard", "pairs", "bytes", "bytes/pair",
                  "samples");
    std::cout << header;
    std::uintmax_t total = 0;
    for (std::size_t k = 0; k < m.shards.size(); ++k) {
      const auto& s = m.shards[k];
      std::error_code ec;
      const auto bytes = std::filesystem::file_size(std::filesystem::path(cache) / s.file, ec);
      total += ec ? 0 : bytes;
      if (k < 10 || parsed.vm.count("all-shards"))
        std::cout << row(s.file, s.pairs, ec ? 0 : bytes, s.first_sample + " .. " + s.last_sample);
      else if (k == 10)
        std::cout << "... (" << m.shards.size() - 10 << " more; --all-shards lists them)\n";
    }
    std::cout << row("total (" + std::to_string(m.shards.size()) + " shards)", m.pairs(), total, "") << "\n";
    std::cout << "parameters:";
    const nlohmann::json parameters = m.parameters.to_json();  // items() must not outlive it
    for (const auto& [key, value] : parameters.items()) std::cout << " " << key << "=" << value.dump();
    std::cout << "\nplan: pairs [" << m.plan.begin << ", " << m.plan.end << ") of " << m.plan.total << ", digest "
              << m.plan.digest << "\n";
    for (const auto& n : m.notes) std::cout << "note: " << n << "\n";
    std::map<std::string, int> by_stage;
    for (const auto& d : m.defects) ++by_stage[d.stage];
    std::cout << "defects: " << m.defects.size() << " samples";
    for (const auto& [stage, n] : by_stage) std::cout << ", " << n << " at " << stage;
    std::cout << "\n";
    for (std::size_t k = 0; k < m.defects.size() && k < 10; ++k)
      std::cout << "  " << m.defects[k].sample << " (" << m.defects[k].stage << "): " << m.defects[k].reason << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
