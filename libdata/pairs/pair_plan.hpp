#pragma once
// The TimCLR pair plan: which frames of which videos become training pairs. A pure function of
// (catalog entries, delta_t, pairs per video or total pairs, mode, seed): the same inputs give the
// same plan on any machine, any thread count and any order of discovery. Each sample's draws come
// from a counter-based hash of (seed, sample id), so adding or removing other samples never
// changes the frames chosen for a sample (with --pairs-per-video).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "libdata/ntu/catalog.hpp"
#include "libdata/pairs/plan_options.hpp"

namespace timclr::pairs {

struct PlannedPair {
  ntu::SampleId sample;
  long t1 = 0;
  long t2 = 0;
  friend bool operator==(const PlannedPair& a, const PlannedPair& b) {
    return a.sample == b.sample && a.t1 == b.t1 && a.t2 == b.t2;
  }
};

struct SkippedSample {
  std::string sample;
  std::string reason;  // e.g. "40 usable frames < delta_t + 1 = 51"
};

struct PairPlan {
  // Ordered by sample id, then t1; the pairs of one sample are contiguous.
  std::vector<PlannedPair> pairs;
  std::vector<SkippedSample> skipped;  // samples left out, by sample id
  std::size_t offset = 0;              // index of pairs[0] in the whole plan (worker slices)
  // XXH3-128 hex over every (sample, t1, t2): two plans are equal iff their digests are.
  std::string digest() const;
};

// Validates `options` (pairs::validate) and plans
// the given entries (already filtered). A sample is skipped, and listed, when it is not usable or
// has fewer than delta_t + 1 usable frames. Within a sample the t1 are distinct while the sample
// has enough start frames, and sorted so that one sequential decode serves all its pairs.
PairPlan make_pair_plan(const std::vector<ntu::CatalogEntry>& entries, const PlanOptions& options);

// Worker `worker` of `workers` (0-based): a contiguous run of whole samples, balanced by pair
// count. Slices are disjoint, their concatenation in worker order is the whole plan, and each
// video belongs to exactly one worker. Skipped samples are reported by worker 0 only.
// DataError unless 0 <= worker < workers.
PairPlan worker_slice(const PairPlan& plan, int worker, int workers);

// One sample's contiguous run of pairs inside a plan: [begin, end) into plan.pairs.
struct SampleRun {
  std::size_t begin = 0, end = 0;
};
std::vector<SampleRun> sample_runs(const PairPlan& plan);

// The distinct frame indices (ascending) that pairs [run.begin, run.end) need.
std::vector<long> frames_needed(const PairPlan& plan, const SampleRun& run);

}  // namespace timclr::pairs
