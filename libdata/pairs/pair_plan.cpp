#include "libdata/pairs/pair_plan.hpp"

#include <xxhash.h>

#include <algorithm>
#include <cstdio>
#include <set>

#include "libdata/core/error.hpp"
#include "libdata/core/random.hpp"

namespace timclr::pairs {
namespace {

// The random stream of one sample: depends on the seed and the sample id only. Its key chains
// the finaliser f: f(seed ^ f(xxh3(id) ^ f(purpose))); draw n (n = 1, 2, ...) is then the
// SplitMix64 sequence from that key, f(key + n * gamma).
class SampleStream {
 public:
  SampleStream(std::uint64_t seed, const ntu::SampleId& id, std::uint64_t purpose) : stream_(key(seed, id, purpose)) {}
  std::uint64_t next() { return stream_.next(); }
  // Uniform in [0, n) by the modulo rule (core/random.hpp); its bias is below 2^-40 for any
  // realistic frame count.
  long modulo(long n) { return static_cast<long>(stream_.modulo(static_cast<std::uint64_t>(n))); }

 private:
  static std::uint64_t key(std::uint64_t seed, const ntu::SampleId& id, std::uint64_t purpose) {
    const std::string text = id.str();
    return mix64_finalise(seed ^ mix64_finalise(XXH3_64bits(text.data(), text.size()) ^ mix64_finalise(purpose)));
  }
  SplitMix64 stream_;
};

constexpr std::uint64_t kStartFrames = 1, kExtraPair = 2;

// `count` start frames out of [0, range): distinct while count <= range (Floyd's algorithm),
// whole rounds of every start frame beyond that. Sorted, so one sequential decode serves them.
std::vector<long> draw_start_frames(SampleStream& stream, long range, long count) {
  std::vector<long> out;
  for (long round = 0; round + range <= count; round += range)
    for (long t = 0; t < range; ++t) out.push_back(t);
  const long rest = count % range;
  std::set<long> chosen;
  for (long j = range - rest; j < range; ++j) {
    const long t = stream.modulo(j + 1);
    chosen.insert(chosen.count(t) ? j : t);
  }
  out.insert(out.end(), chosen.begin(), chosen.end());
  std::sort(out.begin(), out.end());
  return out;
}

// Pairs per eligible sample: K each, or total_pairs spread evenly with the remainder going to
// the samples whose (seed, id) hash is smallest, so the choice does not depend on input order.
std::vector<long> pair_counts(const std::vector<const ntu::CatalogEntry*>& eligible, const PlanOptions& o) {
  std::vector<long> counts(eligible.size(), o.pairs_per_video);
  if (o.total_pairs == 0 || eligible.empty()) return counts;
  const long n = static_cast<long>(eligible.size());
  std::fill(counts.begin(), counts.end(), o.total_pairs / n);
  std::vector<std::pair<std::uint64_t, std::size_t>> rank;
  for (std::size_t i = 0; i < eligible.size(); ++i)
    rank.emplace_back(SampleStream(o.seed, eligible[i]->id, kExtraPair).next(), i);
  std::sort(rank.begin(), rank.end());
  for (long r = 0; r < o.total_pairs % n; ++r) ++counts[rank[static_cast<std::size_t>(r)].second];
  return counts;
}

}  // namespace

std::string PairPlan::digest() const {
  XXH3_state_t* state = XXH3_createState();
  XXH3_128bits_reset(state);
  for (const auto& p : pairs) {
    const std::string line = p.sample.str() + " " + std::to_string(p.t1) + " " + std::to_string(p.t2) + "\n";
    XXH3_128bits_update(state, line.data(), line.size());
  }
  const XXH128_hash_t h = XXH3_128bits_digest(state);
  XXH3_freeState(state);
  char hex[33];
  std::snprintf(hex, sizeof hex, "%016llx%016llx", static_cast<unsigned long long>(h.high64),
                static_cast<unsigned long long>(h.low64));
  return hex;
}

PairPlan make_pair_plan(const std::vector<ntu::CatalogEntry>& entries, const PlanOptions& options) {
  validate(options);
  std::vector<const ntu::CatalogEntry*> sorted;
  sorted.reserve(entries.size());
  for (const auto& e : entries) sorted.push_back(&e);
  std::sort(sorted.begin(), sorted.end(), [](auto* a, auto* b) { return a->id < b->id; });

  PairPlan plan;
  std::vector<const ntu::CatalogEntry*> eligible;
  for (const auto* e : sorted) {
    if (!e->usable())
      plan.skipped.push_back({e->id.str(), "not usable (no frame readable in both RGB and depth)"});
    else if (e->usable_frames < options.delta_t + 1)
      plan.skipped.push_back({e->id.str(), std::to_string(e->usable_frames) + " usable frames < delta_t + 1 = " +
                                               std::to_string(options.delta_t + 1)});
    else
      eligible.push_back(e);
  }
  const std::vector<long> counts = pair_counts(eligible, options);
  const long dt = options.mode == PairMode::kAugmentOnly ? 0 : options.delta_t;
  for (std::size_t i = 0; i < eligible.size(); ++i) {
    SampleStream stream(options.seed, eligible[i]->id, kStartFrames);
    const long range = eligible[i]->usable_frames - options.delta_t;
    for (long t1 : draw_start_frames(stream, range, counts[i])) plan.pairs.push_back({eligible[i]->id, t1, t1 + dt});
  }
  return plan;
}

std::vector<SampleRun> sample_runs(const PairPlan& plan) {
  std::vector<SampleRun> runs;
  for (std::size_t i = 0; i < plan.pairs.size(); ++i) {
    if (runs.empty() || !(plan.pairs[runs.back().begin].sample == plan.pairs[i].sample)) runs.push_back({i, i});
    runs.back().end = i + 1;
  }
  return runs;
}

std::vector<long> frames_needed(const PairPlan& plan, const SampleRun& run) {
  std::vector<long> frames;
  for (std::size_t i = run.begin; i < run.end; ++i) {
    frames.push_back(plan.pairs[i].t1);
    frames.push_back(plan.pairs[i].t2);
  }
  std::sort(frames.begin(), frames.end());
  frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
  return frames;
}

PairPlan worker_slice(const PairPlan& plan, int worker, int workers) {
  if (workers < 1 || worker < 0 || worker >= workers)
    fail("worker must be in [0, workers) and workers >= 1 (got worker " + std::to_string(worker) + " of " +
         std::to_string(workers) + ")");
  PairPlan slice;
  if (worker == 0) slice.skipped = plan.skipped;
  slice.offset = plan.offset + plan.pairs.size();
  const std::size_t total = plan.pairs.size();
  for (const SampleRun& run : sample_runs(plan)) {
    // A sample goes to the worker whose share of the pair index range holds its first pair, so
    // owners ascend along the plan and every slice is one contiguous run.
    const auto owner = static_cast<int>(run.begin * static_cast<std::size_t>(workers) / total);
    if (owner < worker) continue;
    // An empty slice sits where the next worker's slice begins.
    if (slice.pairs.empty()) slice.offset = plan.offset + run.begin;
    if (owner > worker) break;
    slice.pairs.insert(slice.pairs.end(), plan.pairs.begin() + static_cast<long>(run.begin),
                       plan.pairs.begin() + static_cast<long>(run.end));
  }
  return slice;
}

}  // namespace timclr::pairs
