// timclr pairs build: NTU RGB+D, or a sequence catalog of any other source → TimCLR pair shards
// (plan, decode once, register, HDF5).
#include <cmath>
#include <csignal>
#include <iostream>

#include "libdata/core/error.hpp"
#include "libdata/core/progress.hpp"
#include "libdata/pipeline/pair_cache_builder.hpp"
#include "libdata/pipeline/pair_cache_source.hpp"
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

// The source the flags describe: a sequence catalog, or NTU RGB+D. Flags of the other kind are
// refused here, before indexing or reading anything.
pipeline::PairCacheSource source_of(const Args& a, const po::variables_map& vm, int height, ProgressSink& progress) {
  const ntu::SampleFilter filter = filter_from(vm);
  if (a.sequences.empty()) {
    if (a.delta_t_seconds != 0) fail("--delta-t-seconds needs --sequences (NTU counts frames)");
    pipeline::NtuSourceOptions o;
    o.root = a.root;
    o.catalog = a.catalog;
    o.registration = a.registration;
    o.filter = filter;
    o.threads = a.build.threads;
    o.progress = &progress;
    return pipeline::ntu_source(o, height);
  }
  if (!a.root.empty() || !a.catalog.empty() || !a.registration.empty())
    fail("--sequences replaces --root, --catalog and --registration (they describe NTU RGB+D)");
  if (filter.describe() != ntu::SampleFilter().describe())
    fail("the NTU filters (--setups, --benchmark, ...) select NTU samples; a sequence catalog has none");
  if (a.delta_t_seconds != 0 && !vm["delta-t"].defaulted())
    fail("give --delta-t (frames) or --delta-t-seconds, not both");
  return pipeline::sequence_source(a.sequences, height);
}

int report(const Args& a, const pipeline::PairCacheOptions& o, const pipeline::PairCacheReport& r,
           std::size_t samples) {
  std::cout << "cache " << a.out << ": " << r.pairs << " pairs of " << r.planned << " planned, "
            << r.kept_shards + r.written_shards << " shards (" << r.kept_shards << " kept from an earlier run), "
            << r.defects << " defective samples (see manifest.json), " << o.width << "x" << o.height << "\n";
  if (r.pairs > 0) return 0;
  std::cerr << "timclr: error: " << a.out << " holds no pair: " << samples << " samples given, " << r.planned
            << " pairs planned, " << r.defects
            << " samples skipped or failed (their reasons: manifest.json's defects, or `timclr shards inspect " << a.out
            << "`); a sample needs delta-t + 1 = " << o.plan.delta_t + 1 << " usable frames\n";
  return 1;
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
    if (a.delta_t_seconds < 0 || !std::isfinite(a.delta_t_seconds)) fail("--delta-t-seconds must be positive");
    Progress terminal;
    const pipeline::PairCacheSource source = source_of(a, parsed.vm, static_cast<int>(size), terminal);
    for (const auto& line : source.messages) std::cout << line << "\n";
    if (a.delta_t_seconds > 0) {
      o.plan.delta_t = pipeline::delta_t_frames(source, a.delta_t_seconds);
      std::cout << "delta-t: " << a.delta_t_seconds << " s = " << o.plan.delta_t << " frames at the sequences' median "
                << std::round(source.frame_rate * 100) / 100 << " frames/s\n";
    }
    o.registration = source.registration;
    o.filter = source.filter;
    o.notes.insert(o.notes.end(), source.notes.begin(), source.notes.end());
    o.out = a.out;
    o.width = source.frame.width;
    o.height = source.frame.height;
    o.progress = &terminal;
    o.overwrite = parsed.vm.count("overwrite") > 0;
    if (a.kill_after > 0)
      o.after_pair = [limit = a.kill_after](std::int64_t n) {
        if (n >= limit) std::raise(SIGKILL);
      };
    return report(a, o, pipeline::build_pair_cache(source.entries, o, source.load), source.entries.size());
  });
}

}  // namespace timclr::cli
