#include "libdata/pipeline/pair_cache_builder.hpp"

#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <map>
#include <memory>

#include "libdata/core/directory_lock.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/pipeline/cache_swap.hpp"
#include "libdata/pipeline/pair_views.hpp"
#include "libdata/pipeline/shard_sink.hpp"
#include "libdata/shards/manifest.hpp"
#include "libdata/shards/shard_file.hpp"
#include "libdata/shards/shard_reader.hpp"

namespace timclr::pipeline {
namespace {

namespace fs = std::filesystem;
using shards::Manifest;

void validate(const PairCacheOptions& o) {
  if (o.out.empty()) fail("the cache needs an output directory");
  shards::validate(o);
  if (o.threads < 0) fail("threads must be >= 0 (got " + std::to_string(o.threads) + ")");
}

// The parameters as the manifest records them: pairs_per_video is 0 when total_pairs decides.
shards::BuildParameters parameters_of(const PairCacheOptions& o) {
  shards::BuildParameters p = o;
  if (p.plan.total_pairs > 0) p.plan.pairs_per_video = 0;
  return p;
}

bool is_partial(const fs::path& p) { return p.filename().string().find(".partial-") != std::string::npos; }

// Removes what a cache directory may hold from us: the manifest, shards and partial files.
void clear_cache(const fs::path& out) {
  for (const auto& e : fs::directory_iterator(out)) {
    const std::string name = e.path().filename().string();
    if (name == shards::kManifestName || is_partial(e.path()) || e.path().extension() == ".h5") fs::remove(e.path());
  }
}

// Number of leading shards of `old` that pass what `shards verify` checks (digest, layout,
// attributes, pair count, sample range); the rest is redone.
std::size_t verified_prefix(const fs::path& out, const Manifest& old) {
  std::size_t k = 0;
  while (k < old.shards.size() && shards::verify_shard(out, old, old.shards[k]).empty()) ++k;
  return k;
}

// Where prepare_output leaves a build: the shards kept from an earlier run, and whether that run
// had finished (its manifest complete and every shard verified), so there is nothing to do.
struct ResumePoint {
  std::size_t kept_shards = 0;
  bool finished = false;
};

// Opens or starts the cache in `out`: refuses a cache of other parameters, keeps the verified
// shards of an interrupted build, removes partial files. A finished cache is left as it is (its
// manifest is copied into `fresh`).
ResumePoint prepare_output(const PairCacheOptions& o, const pairs::PairPlan& slice, Manifest& fresh,
                           const std::vector<pairs::SampleRun>& runs) {
  const fs::path manifest_path = o.out / shards::kManifestName;
  fs::create_directories(o.out);
  if (!fs::exists(manifest_path)) {
    bool foreign = false;
    for (const auto& e : fs::directory_iterator(o.out))
      foreign |= !is_partial(e.path()) && !is_lock_file(e.path()) && e.path().filename() != kStagingName;
    if (foreign && !o.overwrite)
      fail({o.out.string()},
           "exists, is not empty and holds no manifest.json: not a pair cache (use --overwrite "
           "to clear its .h5 files, or choose another --out)");
    clear_cache(o.out);
    return {};
  }
  Manifest old;
  try {
    old = Manifest::load(o.out);
  } catch (const DataError& e) {
    if (!o.overwrite) fail(std::string(e.what()) + " (use --overwrite to rebuild the cache)");
  }
  if (o.overwrite) {
    clear_cache(o.out);
    return {};
  }
  const std::string diff = shards::differing_parameter(old.parameters, fresh.parameters);
  if (!diff.empty())
    fail({manifest_path.string()}, "the cache was built with " + diff + " = " + old.parameters.to_json()[diff].dump() +
                                       ", this build asks for " + fresh.parameters.to_json()[diff].dump() +
                                       ": use --overwrite to rebuild it, or choose another --out");
  if (old.plan.digest != fresh.plan.digest)
    fail({manifest_path.string()},
         "the pair plan differs from the cache's (the catalog or the filters changed): use "
         "--overwrite to rebuild it, or choose another --out");
  const std::size_t kept = verified_prefix(o.out, old);
  if (old.complete && kept == old.shards.size()) {
    fresh = old;
    return {kept, true};
  }
  const std::size_t resume = std::min(slice.pairs.size(), kept * static_cast<std::size_t>(o.shard_pairs));
  fresh.shards.assign(old.shards.begin(), old.shards.begin() + static_cast<long>(kept));
  // Load defects of samples with pairs in kept shards stay; later ones are found again.
  std::map<std::string, std::size_t> first_pair;
  for (const auto& r : runs) first_pair[slice.pairs[r.begin].sample.str()] = r.begin;
  for (const auto& d : old.defects)
    if (d.stage == "load" && first_pair.count(d.sample) && first_pair[d.sample] < resume) fresh.defects.push_back(d);
  for (const auto& e : fs::directory_iterator(o.out)) {
    bool keep = !is_partial(e.path());
    if (e.path().extension() == ".h5") {
      keep = false;
      for (const auto& s : fresh.shards) keep |= e.path().filename() == s.file;
    }
    if (!keep) fs::remove(e.path());
  }
  return {kept, false};
}

// Decodes one sample's frames and assembles and compresses its pairs. A DataError (bad input, or a
// libav / HDF5 / OpenCV error translated at that boundary) makes the sample a defect; any other
// exception is a bug and stops the build.
SampleResult load_sample(const pairs::PairPlan& slice, const pairs::SampleRun& run, const ntu::CatalogEntry& entry,
                         const PairCacheOptions& o, const FrameLoader& load) {
  SampleResult result{run, {}, {}};
  try {
    const std::vector<long> wanted = pairs::frames_needed(slice, run);
    std::map<long, rgbd::RgbdFrame> frames;
    for (auto& f : load(entry, wanted, cv::Size(o.width, o.height))) frames[f.index] = std::move(f);
    for (long t : wanted) {
      const auto it = frames.find(t);
      if (it == frames.end()) fail(Where::in_sample(entry.id.str(), t), "the loader did not deliver this frame");
      const rgbd::RgbdFrame& f = it->second;
      if (f.rgb.type() != CV_8UC3 || f.depth.type() != CV_16UC1 || f.rgb.size() != cv::Size(o.width, o.height) ||
          f.depth.size() != f.rgb.size())
        fail(Where::in_sample(entry.id.str(), t), "frame has the wrong size or type for the cache");
    }
    const ntu::SampleId& id = entry.id;
    for (std::size_t i = run.begin; i < run.end; ++i) {
      const pairs::PlannedPair& p = slice.pairs[i];
      shards::PairRecord rec;
      rec.meta = {id.str(),
                  static_cast<int>(p.t1),
                  static_cast<int>(p.t2),
                  id.setup,
                  id.camera,
                  id.performer,
                  id.replication,
                  id.action,
                  static_cast<std::int64_t>(slice.offset + i)};
      rec.rgb[0] = frames[p.t1].rgb;
      rec.depth[0] = frames[p.t1].depth;
      rec.rgb[1] = frames[p.t2].rgb;
      rec.depth[1] = frames[p.t2].depth;
      // Compressing here, on the pipeline's parallel stage, keeps the single writer cheap.
      result.pairs.push_back(shards::encode_pair(rec, o.height, o.width, o.deflate_level));
      if (o.views > 0)
        encode_views(rec, o.views, augment::AugmentConfig::for_mode(o.plan.mode), o.plan.seed, slice.offset + i,
                     o.deflate_level, result.pairs.back());
    }
  } catch (const DataError& e) {
    result.pairs.clear();
    result.error = e.what();
  }
  return result;
}

// Decodes runs[first..] on o.threads threads, at most 2 samples per thread in flight (memory does
// not grow with the dataset), and hands each result to the sink in plan order.
void run_pipeline(const std::vector<ntu::CatalogEntry>& entries, const pairs::PairPlan& slice,
                  const std::vector<pairs::SampleRun>& runs, std::size_t first, const PairCacheOptions& o,
                  const FrameLoader& load, ShardSink& sink) {
  std::map<std::string, const ntu::CatalogEntry*> by_id;
  for (const auto& e : entries) by_id[e.id.str()] = &e;
  std::size_t next = first;
  auto source = [&](tbb::flow_control& fc) -> std::size_t {
    if (next == runs.size()) fc.stop();
    return next < runs.size() ? next++ : 0;
  };
  using Result = std::shared_ptr<SampleResult>;
  auto decode = [&](std::size_t k) {
    const pairs::SampleRun& run = runs[k];
    const auto& entry = *by_id.at(slice.pairs[run.begin].sample.str());
    return std::make_shared<SampleResult>(load_sample(slice, run, entry, o, load));
  };
  auto write = [&](const Result& r) { sink.take(*r); };
  tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);
  const auto tokens = static_cast<std::size_t>(2 * arena.max_concurrency());
  arena.execute([&] {
    tbb::parallel_pipeline(tokens, tbb::make_filter<void, std::size_t>(tbb::filter_mode::serial_in_order, source) &
                                       tbb::make_filter<std::size_t, Result>(tbb::filter_mode::parallel, decode) &
                                       tbb::make_filter<Result, void>(tbb::filter_mode::serial_in_order, write));
  });
}

// The build proper, into o.out, under the caller's lock.
PairCacheReport build_locked(const std::vector<ntu::CatalogEntry>& entries, const PairCacheOptions& o,
                             const FrameLoader& load) {
  const auto start = std::chrono::steady_clock::now();
  const pairs::PairPlan whole = pairs::make_pair_plan(entries, o.plan);
  const pairs::PairPlan slice = pairs::worker_slice(whole, o.worker, o.workers);
  const std::vector<pairs::SampleRun> runs = pairs::sample_runs(slice);

  Manifest manifest;
  manifest.parameters = parameters_of(o);
  manifest.plan = {whole.digest(), static_cast<std::int64_t>(whole.pairs.size()),
                   static_cast<std::int64_t>(slice.offset),
                   static_cast<std::int64_t>(slice.offset + slice.pairs.size())};
  manifest.notes = o.notes;
  const ResumePoint point = prepare_output(o, slice, manifest, runs);
  const std::int64_t kept_shards = static_cast<std::int64_t>(manifest.shards.size());
  PairCacheReport report;
  report.planned = static_cast<std::int64_t>(slice.pairs.size());
  report.kept_shards = kept_shards;
  if (point.finished) {  // a rerun of a finished build: decode nothing, rewrite nothing
    report.pairs = manifest.pairs();
    report.defects = static_cast<std::int64_t>(manifest.defects.size());
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return report;
  }
  const std::size_t resume = std::min(slice.pairs.size(), point.kept_shards * static_cast<std::size_t>(o.shard_pairs));
  std::vector<shards::Defect> defects;
  for (const auto& s : slice.skipped) defects.push_back({s.sample, "plan", s.reason, 0});
  defects.insert(defects.end(), manifest.defects.begin(), manifest.defects.end());
  manifest.defects = defects;
  manifest.save(o.out);

  ProgressReport progress(o.progress, "pairs build", slice.pairs.size() - resume, "pairs");
  ShardSink sink(o, slice, manifest, point.kept_shards, progress);
  std::size_t first = 0;
  while (first < runs.size() && runs[first].end <= resume) ++first;
  run_pipeline(entries, slice, runs, first, o, load, sink);
  sink.finish();
  progress.finish();
  manifest.complete = true;
  manifest.save(o.out);

  report.pairs = manifest.pairs();
  report.written_shards = sink.written_shards();
  report.defects = static_cast<std::int64_t>(manifest.defects.size());
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

// A staging cache left by an interrupted overwrite that this build cannot resume goes.
void discard_incompatible_staging(const PairCacheOptions& staged, const std::vector<ntu::CatalogEntry>& entries) {
  if (!fs::exists(staged.out)) return;
  try {
    const Manifest m = Manifest::load(staged.out);
    if (shards::differing_parameter(m.parameters, parameters_of(staged)).empty() &&
        m.plan.digest == pairs::make_pair_plan(entries, staged.plan).digest())
      return;
  } catch (const DataError&) {
  }
  fs::remove_all(staged.out);
}

}  // namespace

PairCacheReport build_pair_cache(const std::vector<ntu::CatalogEntry>& entries, const PairCacheOptions& o,
                                 const FrameLoader& load) {
  validate(o);
  // One writer per cache, for the whole build: a second one fails here, naming the holder.
  const DirectoryLock lock(o.out, "pairs build");
  finish_pending_swap(o.out);
  if (o.overwrite && fs::exists(o.out / shards::kManifestName)) {
    // Replacing a cache: build beside it, swap at the end; the old one stays usable meanwhile.
    PairCacheOptions staged = o;
    staged.out = staging_dir(o.out);
    staged.overwrite = false;
    discard_incompatible_staging(staged, entries);
    const PairCacheReport report = build_locked(entries, staged, load);
    swap_in_staged_cache(o.out);
    return report;
  }
  // Not replacing: a staging folder of an abandoned overwrite is only dead weight.
  fs::remove_all(staging_dir(o.out));
  return build_locked(entries, o, load);
}

}  // namespace timclr::pipeline
