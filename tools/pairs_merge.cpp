// timclr pairs merge: join the caches of `pairs build --worker I --workers N` into one.
#include <iostream>

#include "libdata/pipeline/pair_cache_merge.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

int pairs_merge(int argc, char** argv) {
  po::options_description options("options");
  std::vector<std::string> inputs;
  std::string out;
  options.add_options()("caches", po::value(&inputs)->required(), "worker caches (positional)")(
      "out", po::value(&out)->required(), "merged cache directory (new or empty; shards are hard-linked)");
  po::positional_options_description positional;
  positional.add("caches", -1);
  auto parsed = parse(argc, argv, "timclr pairs merge CACHE_1 ... CACHE_N --out CACHE", options, positional);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    const auto m = pipeline::merge_pair_caches({inputs.begin(), inputs.end()}, out);
    std::cout << "merged " << inputs.size() << " caches into " << out << ": " << m.pairs() << " pairs in "
              << m.shards.size() << " shards, " << m.defects.size() << " defective samples\n";
    return 0;
  });
}

}  // namespace timclr::cli
