// timclr ntu index: catalog an NTU RGB+D root (frame counts, usable range, defects).
#include <algorithm>
#include <iostream>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/progress.hpp"
#include "libdata/ntu/indexer.hpp"
#include "tools/cli.hpp"
#include "tools/ntu_filter_options.hpp"

namespace timclr::cli {

int ntu_index(int argc, char** argv) {
  po::options_description options("options");
  std::string root, out, missing, count_by, depth;
  int threads = 0;
  options.add_options()("root", po::value(&root)->required(), "NTU RGB+D release root")(
      "out", po::value(&out)->default_value("catalog.json"), "catalog file (re-used incrementally if it exists)")(
      "missing-skeletons", po::value(&missing),
      "official missing-skeleton list (3 header lines, one id a line); default: the list under its official "
      "name in --root, if there (NTU_RGBD120_samples_with_missing_skeletons.txt, else the NTU60 one)")(
      "count-by", po::value(&count_by)->default_value("packets"),
      "RGB frame counting: packets (demux only) or decode (decode every frame)")(
      "depth", po::value(&depth)->default_value("masked"),
      "which depth release a sample takes when both are there: masked (nturgb+d_depth_masked) or full "
      "(nturgb+d_depth, the whole room); a sample with only one takes that one")(
      "threads", po::value(&threads)->default_value(0), "worker threads (0 = all cores)")(
      "rebuild", "ignore an existing catalog at --out");
  add_filter_options(options);
  auto parsed =
      parse(argc, argv, "timclr ntu index --root DIR [--out catalog.json] [--missing-skeletons FILE]", options);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    ntu::IndexOptions o;
    o.root = root;
    o.filter = filter_from(parsed.vm);
    o.missing_skeletons = missing;
    if (missing.empty())
      for (const char* official :
           {"NTU_RGBD120_samples_with_missing_skeletons.txt", "NTU_RGBD_samples_with_missing_skeletons.txt"})
        if (std::filesystem::is_regular_file(std::filesystem::path(root) / official)) {
          o.missing_skeletons = std::filesystem::path(root) / official;
          std::cout << "using the official missing-skeleton list " << o.missing_skeletons.string()
                    << " (found in --root; --missing-skeletons FILE picks another)\n";
          break;
        }
    o.threads = threads;
    if (depth == "full")
      o.prefer_full_depth = true;
    else if (depth != "masked")
      fail("--depth must be 'masked' or 'full', got '" + depth + "'");
    if (count_by == "decode")
      o.count_by = ntu::CountBy::kDecode;
    else if (count_by != "packets")
      fail("--count-by must be 'packets' or 'decode'");
    ntu::Catalog previous;
    if (!parsed.vm.count("rebuild") && std::filesystem::exists(out)) {
      try {
        previous = ntu::Catalog::from_json(read_json(out));
        o.previous = &previous;
      } catch (const DataError& e) {
        std::cerr << "timclr: warning: ignoring unreadable previous catalog: " << e.what() << "\n";
      }
    }
    ntu::IndexStats stats;
    Progress terminal;
    o.progress = &terminal;
    const ntu::Catalog catalog = ntu::index_catalog(o, &stats);
    write_json_atomic(out, catalog.to_json());
    std::cout << ntu::defect_summary(catalog) << "indexed " << stats.indexed << ", reused " << stats.reused
              << " unchanged; filter " << o.filter.describe() << "\nwrote " << out << "\n";
    if (!stats.ignored.empty()) {
      std::cout << "ignored " << stats.ignored.size() << " files whose names are not NTU sample ids "
                << "(SsssCcccPpppRrrrAaaa_rgb.avi):";
      for (std::size_t k = 0; k < std::min<std::size_t>(3, stats.ignored.size()); ++k)
        std::cout << (k ? ", " : " ") << stats.ignored[k];
      std::cout << (stats.ignored.size() > 3 ? ", ..." : "")
                << "\n  (your own RGB-D videos or frame folders: `timclr sequences index`, see schemas/sequences.md)\n";
    }
    std::size_t usable = 0;
    for (const auto& e : catalog.samples) usable += e.usable();
    if (usable == 0) {
      std::cerr << "timclr: error: " << root << ": no usable sample (" << catalog.samples.size()
                << " found; a sample needs a readable RGB video and 512x424 depth frames: see the defects above)\n";
      return 1;
    }
    return 0;
  });
}

}  // namespace timclr::cli
