// timclr shards inspect: a summary table of a pair cache (shards, pairs, bytes, parameters, defects).
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/shards/detection_shard_writer.hpp"
#include "libdata/shards/manifest.hpp"
#include "libdata/shards/shard_file.hpp"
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

// Detection shards: one line per shard from the manifest; a missing shard fails the summary.
int inspect_detection_shards(const std::string& cache) {
  const auto m = read_json(std::filesystem::path(cache) / "manifest.json");
  std::cout << "detection shards " << cache << ": dataset " << m.value("dataset", "") << ", split "
            << m.value("split", "") << ", " << m.value("size", 0) << " px\n\n";
  char header[128];
  std::snprintf(header, sizeof header, "%-36s %8s %8s %14s\n", "shard", "images", "boxes", "bytes");
  std::cout << header;
  int missing = 0;
  for (const auto& s : m.at("shards")) {
    const std::string file = s.value("file", "");
    std::error_code ec;
    const auto bytes = std::filesystem::file_size(std::filesystem::path(cache) / file, ec);
    char line[256];
    std::snprintf(line, sizeof line, "%-36s %8lld %8lld %14s\n", file.c_str(),
                  static_cast<long long>(s.value("images", 0)), static_cast<long long>(s.value("boxes", 0)),
                  ec ? "MISSING" : std::to_string(bytes).c_str());
    std::cout << line;
    if (ec) {
      ++missing;
      std::cerr << "timclr: error: " << (std::filesystem::path(cache) / file).string() << ": missing\n";
    }
  }
  std::cout << "total: " << m.value("images", 0) << " images, " << m.value("boxes", 0) << " boxes\n";
  return missing ? 1 : 0;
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
    if (shards::is_detection_shard_folder(cache)) return inspect_detection_shards(cache);
    const auto m = shards::Manifest::load(cache);
    std::cout << "cache " << cache << (m.complete ? "" : " (build not complete)") << "\n\n";
    char header[128];
    std::snprintf(header, sizeof header, "%-36s %8s %14s %12s  %s\n", "shard", "pairs", "bytes", "bytes/pair",
                  "samples");
    std::cout << header;
    std::uintmax_t total = 0;
    // A missing or unreadable shard, or one whose header disagrees with the manifest, makes the
    // summary fail (status 1) after the table; `shards verify` checks everything else.
    std::vector<std::string> problems;
    for (std::size_t k = 0; k < m.shards.size(); ++k) {
      const auto& s = m.shards[k];
      const std::filesystem::path path = std::filesystem::path(cache) / s.file;
      std::error_code ec;
      const auto bytes = std::filesystem::file_size(path, ec);
      total += ec ? 0 : bytes;
      std::string note = s.first_sample + " .. " + s.last_sample;
      const std::size_t before = problems.size();
      if (ec) {
        note = "MISSING";
        problems.push_back(path.string() + ": missing");
      } else {
        try {
          shards::PairShardFile file(path, s.pairs);
        } catch (const DataError& e) {
          note = "UNREADABLE (see below)";
          problems.push_back(e.what());
        }
      }
      if (k < 10 || parsed.vm.count("all-shards") || problems.size() > before)
        std::cout << row(s.file, s.pairs, ec ? 0 : bytes, note);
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
    for (const auto& p : problems) std::cerr << "timclr: error: " << p << "\n";
    return problems.empty() ? 0 : 1;
  });
}

}  // namespace timclr::cli
