// The study report's hierarchical bootstrap (study/statistics.hpp): its replicates against an
// exact enumeration of the draws, and its coverage on simulated studies with a known difference,
// beside the images-only interval the reports used before.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <random>

#include "libdata/core/random.hpp"
#include "liblearn/study/statistics.hpp"

namespace timclr::study {
namespace {

double mean(const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / v.size(); }
double variance(const std::vector<double>& v) {  // population
  const double m = mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return s / v.size();
}

TEST(HierarchicalBootstrap, OneGroupMatchesTheEnumeratedDraws) {
  const std::vector<double> values = {0.10, 0.25, 0.31};
  const std::vector<int> group = {0, 0, 0};
  // The reference: all 27 equally likely draws of 3 runs with replacement and their means.
  std::map<long, int> exact;  // mean x 1e6, rounded -> how many of the 27 draws give it
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) ++exact[std::lround((values[i] + values[j] + values[k]) / 3 * 1e6)];
  constexpr int kDraws = 27000;
  std::map<long, int> seen;
  std::vector<double> drawn;
  for (std::uint64_t b = 0; b < kDraws; ++b) {
    drawn.push_back(hierarchical_mean(values, group, hash_keys(9, b)));
    ++seen[std::lround(drawn.back() * 1e6)];
  }
  // Every draw is one of the 10 enumerated means, each at its frequency (within 4 binomial SEs).
  for (const auto& [value, count] : seen) ASSERT_TRUE(exact.count(value)) << value;
  for (const auto& [value, ways] : exact) {
    const double p = ways / 27.0;
    EXPECT_NEAR(seen[value] / static_cast<double>(kDraws), p, 4 * std::sqrt(p * (1 - p) / kDraws)) << value;
  }
  // The replicates' variance: the population variance of the runs over n.
  EXPECT_NEAR(variance(drawn) / (variance(values) / 3), 1.0, 0.04);
  // The same key, the same draw.
  EXPECT_EQ(hierarchical_mean(values, group, 77), hierarchical_mean(values, group, 77));
  EXPECT_DOUBLE_EQ(grouped_mean(values, group), mean(values));
}

TEST(HierarchicalBootstrap, TwoLevelsAddBothSpreadsAndOneSeedAddsNone) {
  // Two pretraining seeds of three finetune seeds each.
  const std::vector<double> values = {0.20, 0.22, 0.27, 0.30, 0.31, 0.35};
  const std::vector<int> group = {4, 4, 4, 9, 9, 9};
  const std::vector<double> a(values.begin(), values.begin() + 3), b(values.begin() + 3, values.end());
  const double ma = mean(a), mb = mean(b);
  EXPECT_DOUBLE_EQ(grouped_mean(values, group), (ma + mb) / 2);
  // Per drawn group: the spread of the group means, plus the group's own spread over its 3 runs;
  // the mean of 2 such draws.
  const std::vector<double> means = {ma, mb};
  const double expected = (variance(means) + (variance(a) / 3 + variance(b) / 3) / 2) / 2;
  std::vector<double> drawn;
  for (std::uint64_t k = 0; k < 40000; ++k) drawn.push_back(hierarchical_mean(values, group, hash_keys(3, k)));
  EXPECT_NEAR(mean(drawn), (ma + mb) / 2, 4 * std::sqrt(expected / 40000));
  EXPECT_NEAR(variance(drawn) / expected, 1.0, 0.03);
  // One run: nothing to resample.
  EXPECT_DOUBLE_EQ(hierarchical_mean({0.4}, {0}, 5), 0.4);
  EXPECT_THROW(hierarchical_mean({0.4, 0.5}, {0}, 5), std::exception);
  EXPECT_THROW(hierarchical_mean({}, {}, 5), std::exception);
}

// Simulated studies: two arms of three finetune seeds, each run scored per test image as
// arm effect + image difficulty (shared by every run) + the run's seed effect + noise. The true
// difference of the arms is known; an interval's coverage is how often it holds it.
struct Coverage {
  double images_only = 0, hierarchical = 0;
};

Coverage simulate(double seed_std, int studies, int replicates) {
  constexpr int kImages = 150, kRuns = 3;
  constexpr double kTrue = 0.02, kImageStd = 0.2, kNoiseStd = 0.2;
  std::mt19937_64 rng(12345);
  std::normal_distribution<double> normal(0.0, 1.0);
  int hold_images = 0, hold_hierarchical = 0;
  for (int s = 0; s < studies; ++s) {
    std::vector<double> difficulty(kImages);
    for (double& d : difficulty) d = kImageStd * normal(rng);
    // score[arm][run][image]
    std::vector<std::vector<std::vector<double>>> score(2, std::vector<std::vector<double>>(kRuns));
    for (int a = 0; a < 2; ++a)
      for (int r = 0; r < kRuns; ++r) {
        const double seed_effect = seed_std * normal(rng);
        for (int i = 0; i < kImages; ++i)
          score[a][r].push_back((a == 0 ? kTrue : 0.0) + difficulty[i] + seed_effect + kNoiseStd * normal(rng));
      }
    std::vector<double> images_only, hierarchical;
    const std::vector<int> group(kRuns, 0);
    for (int b = 0; b < replicates; ++b) {
      KeyedRandom draw(hash_keys(s, b));
      std::vector<int> drawn(kImages);
      for (int& i : drawn) i = static_cast<int>(draw.modulo(kImages));
      std::vector<double> arm_mean[2];
      for (int a = 0; a < 2; ++a)
        for (int r = 0; r < kRuns; ++r) {
          double sum = 0;
          for (int i : drawn) sum += score[a][r][i];
          arm_mean[a].push_back(sum / kImages);
        }
      images_only.push_back(grouped_mean(arm_mean[0], group) - grouped_mean(arm_mean[1], group));
      hierarchical.push_back(hierarchical_mean(arm_mean[0], group, hash_keys(s, b, 0)) -
                             hierarchical_mean(arm_mean[1], group, hash_keys(s, b, 1)));
    }
    const auto holds = [&](const std::vector<double>& v) {
      return quantile(v, 0.025) <= kTrue && kTrue <= quantile(v, 0.975);
    };
    hold_images += holds(images_only);
    hold_hierarchical += holds(hierarchical);
  }
  return {static_cast<double>(hold_images) / studies, static_cast<double>(hold_hierarchical) / studies};
}

TEST(HierarchicalBootstrap, HoldsItsCoverageWhereTheImagesOnlyIntervalDoesNot) {
  // Seed spread 0.02 AP beside an image-sampling spread of about 0.016 per run: the studies'
  // regime (seed std 0.003-0.016 against images-only intervals of +-0.005).
  std::printf("coverage of the 95 %% intervals (400 simulated studies each):\n");
  for (double seed_std : {0.0, 0.01, 0.02, 0.04}) {
    const auto c = simulate(seed_std, 400, 300);
    std::printf("  seed std %.2f: images only %.3f, hierarchical %.3f\n", seed_std, c.images_only, c.hierarchical);
    // Without seed spread both hold; the hierarchical one errs wide (a run's mean already holds
    // its image noise, and the image draw adds it again).
    EXPECT_GT(c.hierarchical, seed_std < 0.03 ? 0.92 : 0.85) << seed_std;
    if (seed_std == 0.0) {
      EXPECT_GT(c.images_only, 0.88);
    }
    if (seed_std >= 0.02) {
      EXPECT_LT(c.images_only, 0.85) << seed_std;
    }
    // Where seeds dominate, 3 seeds resampled give 2/3 of their variance and the interval falls
    // short of 95 % (0.90 here): more seeds, not a wider rule, are the remedy.
    if (seed_std >= 0.04) {
      EXPECT_GT(c.hierarchical - c.images_only, 0.3);
    }
  }
}

}  // namespace
}  // namespace timclr::study
