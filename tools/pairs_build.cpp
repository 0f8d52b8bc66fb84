// timclr pairs build: NTU RGB+D, or a sequence catalog of any other source → TimCLR pair shards
// (plan, decode once, register, HDF5).
#include <cmath>
#include <csignal>
#include <iostream>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/progress.hpp"
#include "libdata/ntu/indexer.hpp"
#include "libdata/pipeline/ntu_frame_loader.hpp"
#include "libdata/pipeline/pair_cache_builder.hpp"
#include "libdata/pipeline/sequence_frame_loader.hpp"
#include "tools/cli.hpp"
#include "tools/ntu_filter_options.hpp"

namespace timclr::cli {
namespace {

// The build parameters are parsed straight into the options the builder takes; their defaults
// are the struct's own (shards::BuildParameters), so the CLI and the library cannot disagree.
struct Args {
  std::string root, out, catalog, registration, mode, sequences;
  double delta_t_seconds = 0;
  long kill_after = 0;
  pipeline::PairCacheOptions build;
};

po::options_description describe(Args& a) {
  const pipeline::PairCacheOptions defaults;
  pipeline::PairCacheOptions& b = a.build;
  po::options_description o("options");
  o.add_options()("root", po::value(&a.root), "NTU RGB+D release root (required unless --catalog names it)")(
      "out", po::value(&a.out)->required(), "cache directory (created; resumed when it holds this build)")(
      "catalog", po::value(&a.catalog), "catalog.json from `timclr ntu index` (default: index --root now)")(
      "registration", po::value(&a.registration), "registration.json from `timclr ntu register` (default: built-in)")(
      "sequences", po::value(&a.sequences),
      "sequences.json from `timclr sequences index`: your own RGB-D sequences instead of NTU RGB+D")(
      "delta-t", po::value(&b.plan.delta_t)->default_value(defaults.plan.delta_t), "frames between t1 and t2")(
      "delta-t-seconds", po::value(&a.delta_t_seconds)->default_value(0, "0"),
      "with --sequences of a timestamped layout (tum): Δt in seconds, as frames at the sequences' median rate")(
      "pairs-per-video", po::value(&b.plan.pairs_per_video)->default_value(defaults.plan.pairs_per_video),
      "pairs drawn from each video")("total-pairs",
                                     po::value(&b.plan.total_pairs)->default_value(defaults.plan.total_pairs),
                                     "spread N pairs over the videos instead")(
      "mode", po::value(&a.mode)->default_value(pairs::to_string(defaults.plan.mode)),
      "combined | augment-only | natural-only")("seed", po::value(&b.plan.seed)->default_value(defaults.plan.seed),
                                                "seed of the pair plan")(
      "size", po::value(&b.height)->default_value(defaults.height),
      "working height (width keeps the aspect ratio, even)")(
      "shard-pairs", po::value(&b.shard_pairs)->default_value(defaults.shard_pairs), "pairs per shard")(
      "threads", po::value(&b.threads)->default_value(defaults.threads), "videos decoded at once (0 = all cores)")(
      "worker", po::value(&b.worker)->default_value(defaults.worker), "this worker's index, 0-based (with --workers)")(
      "workers", po::value(&b.workers)->default_value(defaults.workers), "number of workers sharing the plan")(
      "views", po::value(&b.views)->default_value(defaults.views),
      "augmented 224x224 view pairs to store per pair (view_rgb, view_depth)")(
      "deflate", po::value(&b.deflate_level)->default_value(defaults.deflate_level),
      "zlib level of the frame datasets (0-9)")("overwrite", "rebuild a cache that was built with other parameters")(
      "kill-after-pairs", po::value(&a.kill_after)->default_value(0), "test hook: SIGKILL itself after N pairs");
  add_filter_options(o);
  return o;
}

ntu::Catalog load_catalog(const Args& a, const ntu::SampleFilter& filter, ProgressSink& progress) {
  if (!a.catalog.empty()) {
    ntu::Catalog c = ntu::Catalog::from_json(read_json(a.catalog));
    if (!a.root.empty()) c.root = std::filesystem::absolute(a.root).string();
    return c;
  }
  if (a.root.empty()) fail("give --root (and optionally --catalog)");
  ntu::IndexOptions o;
  o.root = a.root;
  o.filter = filter;
  o.threads = a.build.threads;
  o.progress = &progress;
  return ntu::index_catalog(o);
}

}  // namespace

int pairs_build(int argc, char** argv) {
  Args a;
  auto parsed = parse(argc, argv,
                      "timclr pairs build --root NTU_DIR --out CACHE [--catalog catalog.json] "
                      "[--sequences sequences.json] "
                      "[--registration registration.json] [--delta-t 50] [--pairs-per-video 4 | "
                      "--total-pairs N] [--mode combined] [--seed 0] [--size 256] [--shard-pairs 1024] "
                      "[--threads T] [--worker I --workers N] [--overwrite]",
                      describe(a));
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    pipeline::PairCacheOptions& o = a.build;
    const long size = o.height;
    o.plan.mode = pairs::parse_pair_mode(a.mode);
    // Argument errors first: indexing a large root takes a while. The width is not known yet.
    if (size <= 0 || size % 2) fail("--size must be a positive even number (got " + std::to_string(size) + ")");
    o.width = size;
    shards::validate(o);
    pairs::worker_slice({}, static_cast<int>(o.worker), static_cast<int>(o.workers));
    if (o.plan.total_pairs > 0 && !parsed.vm["pairs-per-video"].defaulted())
      fail("give --pairs-per-video or --total-pairs, not both");
    const ntu::SampleFilter filter = filter_from(parsed.vm);
    Progress terminal;
    std::vector<ntu::CatalogEntry> entries;
    ntu::Catalog catalog;
    sequences::SequenceCatalog own;
    registration::RegistrationTable table;
    pipeline::FrameLoader loader;
    cv::Size frame;
    if (a.delta_t_seconds < 0 || !std::isfinite(a.delta_t_seconds)) fail("--delta-t-seconds must be positive");
    if (a.delta_t_seconds > 0 && a.sequences.empty()) fail("--delta-t-seconds needs --sequences (NTU counts frames)");
    if (!a.sequences.empty()) {
      // Another source: its catalog names the files, the depth scale and the registration.
      if (!a.root.empty() || !a.catalog.empty() || !a.registration.empty())
        fail("--sequences replaces --root, --catalog and --registration (they describe NTU RGB+D)");
      if (filter.describe() != ntu::SampleFilter().describe())
        fail("the NTU filters (--setups, --benchmark, ...) select NTU samples; a sequence catalog has none");
      own = sequences::SequenceCatalog::from_json(read_json(a.sequences), a.sequences);
      if (a.delta_t_seconds > 0) {
        if (!parsed.vm["delta-t"].defaulted()) fail("give --delta-t (frames) or --delta-t-seconds, not both");
        const double fps = sequences::median_frame_rate(own);
        if (!(fps > 0))
          fail(a.sequences + ": --delta-t-seconds needs timestamped sequences (the tum layout); this catalog's " +
               own.layout + " layout has none: give --delta-t in frames");
        o.plan.delta_t = std::max(1L, std::lround(a.delta_t_seconds * fps));
        std::cout << "delta-t: " << a.delta_t_seconds << " s = " << o.plan.delta_t
                  << " frames at the sequences' median " << std::round(fps * 100) / 100 << " frames/s\n";
      }
      entries = sequences::plan_entries(own);
      o.registration = own.digest();
      o.filter = "sequences: " + own.layout + " layout, " + std::to_string(own.sequences.size()) + " sequences";
      o.notes.push_back("source: " + a.sequences + " (" + own.root + "), registration " + own.registration.kind +
                        " from " + own.registration.from);
      frame = pipeline::sequence_frame_size(own, static_cast<int>(size));
      loader = pipeline::sequence_frame_loader(own);
    } else {
      catalog = load_catalog(a, filter, terminal);
      for (const auto& e : catalog.samples)
        if (filter.accepts(e.id)) entries.push_back(e);
      const bool defaults = a.registration.empty();
      table = defaults ? registration::RegistrationTable::defaults()
                       : registration::RegistrationTable::load(a.registration);
      if (defaults) {
        o.notes.push_back("registration: built-in defaults (no --registration given)");
        std::cout << "registration: the nominal Kinect v2 map for every setup and camera (no --registration; "
                     "`timclr ntu register` fits one per setup+camera from the skeletons)\n";
      }
      o.registration = table.digest();
      o.filter = filter.describe();
      frame = pipeline::cache_frame_size(catalog, entries, static_cast<int>(size));
      loader = pipeline::ntu_frame_loader(catalog, table);
    }
    o.out = a.out;
    o.width = frame.width;
    o.height = frame.height;
    o.progress = &terminal;
    o.overwrite = parsed.vm.count("overwrite") > 0;
    if (a.kill_after > 0)
      o.after_pair = [limit = a.kill_after](std::int64_t n) {
        if (n >= limit) std::raise(SIGKILL);
      };
    const auto r = pipeline::build_pair_cache(entries, o, loader);
    std::cout << "cache " << a.out << ": " << r.pairs << " pairs of " << r.planned << " planned, "
              << r.kept_shards + r.written_shards << " shards (" << r.kept_shards << " kept from an earlier run), "
              << r.defects << " defective samples (see manifest.json), " << o.width << "x" << o.height << "\n";
    if (r.pairs == 0) {
      std::cerr << "timclr: error: " << a.out << " holds no pair: " << entries.size() << " samples given, " << r.planned
                << " pairs planned, " << r.defects
                << " samples skipped or failed (their reasons: manifest.json's defects, or `timclr shards inspect "
                << a.out << "`); a sample needs delta-t + 1 = " << o.plan.delta_t + 1 << " usable frames\n";
      return 1;
    }
    return 0;
  });
}

}  // namespace timclr::cli
