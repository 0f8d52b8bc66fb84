// timclr pairs build: NTU RGB+D → TimCLR pair shards (plan, decode once, register, HDF5).
#include <csignal>
#include <iostream>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/ntu/indexer.hpp"
#include "libdata/pipeline/ntu_frame_loader.hpp"
#include "libdata/pipeline/pair_cache_builder.hpp"
#include "tools/cli.hpp"
#include "tools/ntu_filter_options.hpp"

namespace timclr::cli {
namespace {

struct Args {
  std::string root, out, catalog, registration, mode;
  long delta_t = 50, pairs_per_video = 4, total_pairs = 0, shard_pairs = 1024, kill_after = 0;
  std::uint64_t seed = 0;
  int size = 256, threads = 0, worker = 0, workers = 1, views = 0, deflate = 1;
};

po::options_description describe(Args& a) {
  po::options_description o("options");
  o.add_options()("root", po::value(&a.root), "NTU RGB+D release root (required unless --catalog names it)")(
      "out", po::value(&a.out)->required(), "cache directory (created; resumed when it holds this build)")(
      "catalog", po::value(&a.catalog), "catalog.json from `timclr ntu index` (default: index --root now)")(
      "registration", po::value(&a.registration), "registration.json from `timclr ntu register` (default: built-in)")(
      "delta-t", po::value(&a.delta_t)->default_value(50), "frames between t1 and t2")(
      "pairs-per-video", po::value(&a.pairs_per_video)->default_value(4), "pairs drawn from each video")(
      "total-pairs", po::value(&a.total_pairs)->default_value(0), "spread N pairs over the videos instead")(
      "mode", po::value(&a.mode)->default_value("combined"), "combined | augment-only | natural-only")(
      "seed", po::value(&a.seed)->default_value(0), "seed of the pair plan")(
      "size", po::value(&a.size)->default_value(256), "working height (width keeps the aspect ratio, even)")(
      "shard-pairs", po::value(&a.shard_pairs)->default_value(1024), "pairs per shard")(
      "threads", po::value(&a.threads)->default_value(0), "videos decoded at once (0 = all cores)")(
      "worker", po::value(&a.worker)->default_value(0), "this worker's index, 0-based (with --workers)")(
      "workers", po::value(&a.workers)->default_value(1), "number of workers sharing the plan")(
      "views", po::value(&a.views)->default_value(0),
      "augmented 224x224 view pairs to store per pair (view_rgb, view_depth)")(
      "deflate", po::value(&a.deflate)->default_value(1), "zlib level of the frame datasets (0-9)")(
      "overwrite", "rebuild a cache that was built with other parameters")(
      "kill-after-pairs", po::value(&a.kill_after)->default_value(0), "test hook: SIGKILL itself after N pairs");
  add_filter_options(o);
  return o;
}

ntu::Catalog load_catalog(const Args& a, const ntu::SampleFilter& filter) {
  if (!a.catalog.empty()) {
    ntu::Catalog c = ntu::Catalog::from_json(read_json(a.catalog));
    if (!a.root.empty()) c.root = std::filesystem::absolute(a.root).string();
    return c;
  }
  if (a.root.empty()) fail("give --root (and optionally --catalog)");
  ntu::IndexOptions o;
  o.root = a.root;
  o.filter = filter;
  o.threads = a.threads;
  return ntu::index_catalog(o);
}

}  // namespace

int pairs_build(int argc, char** argv) {
  Args a;
  auto parsed = parse(argc, argv,
                      "timclr pairs build --root NTU_DIR --out CACHE [--catalog catalog.json] "
                      "[--registration registration.json] [--delta-t 50] [--pairs-per-video 4 | "
                      "--total-pairs N] [--mode combined] [--seed 0] [--size 256] [--shard-pairs 1024] "
                      "[--threads T] [--worker I --workers N] [--overwrite]",
                      describe(a));
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    // Argument errors first: indexing a large root takes a while.
    pairs::make_pair_plan({}, {a.delta_t, a.pairs_per_video, a.total_pairs, pairs::parse_pair_mode(a.mode), a.seed});
    pairs::worker_slice({}, a.worker, a.workers);
    if (a.size <= 0 || a.size % 2) fail("--size must be a positive even number (got " + std::to_string(a.size) + ")");
    if (a.shard_pairs < 1) fail("--shard-pairs must be >= 1 (got " + std::to_string(a.shard_pairs) + ")");
    if (parsed.vm["total-pairs"].as<long>() > 0 && !parsed.vm["pairs-per-video"].defaulted())
      fail("give --pairs-per-video or --total-pairs, not both");
    const ntu::SampleFilter filter = filter_from(parsed.vm);
    const ntu::Catalog catalog = load_catalog(a, filter);
    std::vector<ntu::CatalogEntry> entries;
    for (const auto& e : catalog.samples)
      if (filter.accepts(e.id)) entries.push_back(e);

    pipeline::PairCacheOptions o;
    const bool defaults = a.registration.empty();
    const auto table =
        defaults ? registration::RegistrationTable::defaults() : registration::RegistrationTable::load(a.registration);
    if (defaults) o.notes.push_back("registration: built-in defaults (no --registration given)");
    o.registration = table.digest();
    o.out = a.out;
    o.plan = {a.delta_t, a.pairs_per_video, a.total_pairs, pairs::parse_pair_mode(a.mode), a.seed};
    const cv::Size size = pipeline::cache_frame_size(catalog, entries, a.size);
    o.width = size.width;
    o.height = size.height;
    o.shard_pairs = a.shard_pairs;
    o.threads = a.threads;
    o.worker = a.worker;
    o.workers = a.workers;
    o.deflate_level = a.deflate;
    o.views = a.views;
    o.filter = filter.describe();
    o.overwrite = parsed.vm.count("overwrite") > 0;
    if (a.kill_after > 0)
      o.after_pair = [limit = a.kill_after](std::int64_t n) {
        if (n >= limit) std::raise(SIGKILL);
      };
    const auto r = pipeline::build_pair_cache(entries, o, pipeline::ntu_frame_loader(catalog, table));
    std::cout << "cache " << a.out << ": " << r.pairs << " pairs of " << r.planned << " planned, "
              << r.kept_shards + r.written_shards << " shards (" << r.kept_shards << " kept from an earlier run), "
              << r.defects << " defective samples (see manifest.json), " << o.width << "x" << o.height << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
