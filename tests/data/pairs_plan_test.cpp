// The pair plan: deterministic, order-independent, mode semantics, short videos skipped,
// worker slices disjoint and complete.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

#include "libdata/core/error.hpp"
#include "libdata/pairs/pair_plan.hpp"

using namespace timclr;
using pairs::make_pair_plan;
using pairs::PairMode;
using pairs::PlanOptions;

namespace {

ntu::CatalogEntry entry(int performer, int action, long frames) {
  ntu::CatalogEntry e;
  e.id = {1, 1 + action % 3, performer, 1, action, {}};
  e.usable_frames = frames;
  return e;
}

std::vector<ntu::CatalogEntry> catalog(int n, long frames = 120) {
  std::vector<ntu::CatalogEntry> out;
  for (int i = 0; i < n; ++i) out.push_back(entry(1 + i / 10, 1 + i % 10, frames + i));
  return out;
}

}  // namespace

TEST(PairPlan, SameInputsGiveTheSamePlanInAnyInputOrder) {
  auto entries = catalog(30);
  const auto a = make_pair_plan(entries, {});
  std::shuffle(entries.begin(), entries.end(), std::mt19937(7));
  const auto b = make_pair_plan(entries, {});
  EXPECT_EQ(a.pairs, b.pairs);
  EXPECT_EQ(a.digest(), b.digest());
  EXPECT_EQ(a.pairs.size(), 30u * 4u);
}

TEST(PairPlan, ASamplesPairsDoNotDependOnOtherSamples) {
  const auto all = catalog(20);
  const std::vector<ntu::CatalogEntry> one = {all[7]};
  const auto whole = make_pair_plan(all, {});
  const auto alone = make_pair_plan(one, {});
  std::vector<pairs::PlannedPair> from_whole;
  for (const auto& p : whole.pairs)
    if (p.sample == all[7].id) from_whole.push_back(p);
  EXPECT_EQ(from_whole, alone.pairs);
}

TEST(PairPlan, SeedChangesTheDraws) {
  PlanOptions other;
  other.seed = 1;
  EXPECT_NE(make_pair_plan(catalog(10), {}).digest(), make_pair_plan(catalog(10), other).digest());
}

TEST(PairPlan, CombinedPairsAreDeltaTApartWithinTheUsableRange) {
  const auto entries = catalog(10);
  const auto plan = make_pair_plan(entries, {});
  for (const auto& p : plan.pairs) {
    const auto it = std::find_if(entries.begin(), entries.end(), [&](const auto& e) { return e.id == p.sample; });
    EXPECT_EQ(p.t2 - p.t1, 50);
    EXPECT_GE(p.t1, 0);
    EXPECT_LT(p.t2, it->usable_frames);
  }
}

TEST(PairPlan, AugmentOnlyUsesTheSameFrameTwiceAndTheCombinedT1) {
  PlanOptions augment;
  augment.mode = PairMode::kAugmentOnly;
  const auto combined = make_pair_plan(catalog(10), {});
  const auto plan = make_pair_plan(catalog(10), augment);
  ASSERT_EQ(plan.pairs.size(), combined.pairs.size());
  for (std::size_t i = 0; i < plan.pairs.size(); ++i) {
    EXPECT_EQ(plan.pairs[i].t1, plan.pairs[i].t2);
    EXPECT_EQ(plan.pairs[i].t1, combined.pairs[i].t1);
  }
}

TEST(PairPlan, NaturalOnlyPlansTheSamePairsAsCombined) {
  PlanOptions natural;
  natural.mode = PairMode::kNaturalOnly;
  EXPECT_EQ(make_pair_plan(catalog(10), natural).pairs, make_pair_plan(catalog(10), {}).pairs);
}

TEST(PairPlan, StartFramesOfASampleAreDistinctAndSorted) {
  PlanOptions many;
  many.pairs_per_video = 20;
  const auto plan = make_pair_plan({entry(1, 1, 80)}, many);  // 30 start frames for 20 pairs
  ASSERT_EQ(plan.pairs.size(), 20u);
  std::set<long> starts;
  for (std::size_t i = 0; i < plan.pairs.size(); ++i) {
    starts.insert(plan.pairs[i].t1);
    if (i) {
      EXPECT_LT(plan.pairs[i - 1].t1, plan.pairs[i].t1);
    }
  }
  EXPECT_EQ(starts.size(), 20u);
}

TEST(PairPlan, MorePairsThanStartFramesReusesEveryStartFrame) {
  PlanOptions many;
  many.pairs_per_video = 7;
  const auto plan = make_pair_plan({entry(1, 1, 53)}, many);  // 3 start frames
  ASSERT_EQ(plan.pairs.size(), 7u);
  for (const auto& p : plan.pairs) EXPECT_LE(p.t1, 2);
}

TEST(PairPlan, ShortAndUnusableVideosAreSkippedAndCounted) {
  auto entries = catalog(5);
  entries.push_back(entry(9, 1, 50));  // needs 51 frames for delta_t 50
  entries.push_back(entry(9, 2, 0));   // not usable
  const auto plan = make_pair_plan(entries, {});
  EXPECT_EQ(plan.pairs.size(), 5u * 4u);
  ASSERT_EQ(plan.skipped.size(), 2u);
  EXPECT_NE(plan.skipped[0].reason.find("50 usable frames"), std::string::npos) << plan.skipped[0].reason;
  EXPECT_NE(plan.skipped[1].reason.find("not usable"), std::string::npos);
}

TEST(PairPlan, TotalPairsAreSpreadOverTheSamples) {
  PlanOptions total;
  total.total_pairs = 23;
  const auto plan = make_pair_plan(catalog(10), total);
  EXPECT_EQ(plan.pairs.size(), 23u);
  for (const auto& run : pairs::sample_runs(plan)) {
    EXPECT_GE(run.end - run.begin, 2u);
    EXPECT_LE(run.end - run.begin, 3u);
  }
}

TEST(PairPlan, WorkerSlicesAreDisjointWholeSamplesAndJoinToThePlan) {
  const auto plan = make_pair_plan(catalog(25), {});
  std::vector<pairs::PlannedPair> joined;
  std::set<std::string> seen;
  for (int w = 0; w < 3; ++w) {
    const auto slice = pairs::worker_slice(plan, w, 3);
    EXPECT_EQ(slice.offset, joined.size());
    std::set<std::string> mine;
    for (const auto& p : slice.pairs) mine.insert(p.sample.str());
    for (const auto& s : mine) EXPECT_TRUE(seen.insert(s).second) << s << " is in two slices";
    joined.insert(joined.end(), slice.pairs.begin(), slice.pairs.end());
  }
  EXPECT_EQ(joined, plan.pairs);
}

TEST(PairPlan, FramesNeededAreUniqueAndAscending) {
  PlanOptions augment;
  augment.mode = PairMode::kAugmentOnly;
  const auto plan = make_pair_plan({entry(1, 1, 120)}, augment);
  const auto frames = pairs::frames_needed(plan, pairs::sample_runs(plan).at(0));
  EXPECT_EQ(frames.size(), 4u);
  EXPECT_TRUE(std::is_sorted(frames.begin(), frames.end()));
}

TEST(PairPlan, BadOptionsAreClearErrors) {
  PlanOptions bad;
  bad.pairs_per_video = 0;
  EXPECT_THROW(make_pair_plan(catalog(1), bad), DataError);
  bad = {};
  bad.delta_t = -1;
  EXPECT_THROW(make_pair_plan(catalog(1), bad), DataError);
  EXPECT_THROW(pairs::worker_slice({}, 3, 3), DataError);
  EXPECT_THROW(pairs::parse_pair_mode("both"), DataError);
  EXPECT_EQ(pairs::parse_pair_mode("augment-only"), PairMode::kAugmentOnly);
}
