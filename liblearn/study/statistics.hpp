#pragma once
// The statistics of a study report: mean and spread over seeds, percentile bootstrap
// intervals, and the rank tests the paper uses (Kruskal-Wallis across arms, then Dunn's
// pairwise tests with Bonferroni's correction). Ties get average ranks and the usual tie
// corrections, as scipy.stats.kruskal and scikit-posthocs' posthoc_dunn apply them.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace timclr::study {

struct Spread {
  std::size_t n = 0;
  double mean = 0;
  double std = 0;  // sample standard deviation (n - 1 in the denominator); 0 when n < 2
};
Spread spread(const std::vector<double>& values);

// The q-quantile (0 <= q <= 1) by linear interpolation between order statistics (numpy's
// default). DataError on an empty sample.
double quantile(std::vector<double> values, double q);

// 1-based ranks of the pooled values, ties given their average rank.
std::vector<double> average_ranks(const std::vector<double>& values);

// One replicate of an arm's mean AP under the hierarchical bootstrap: the arm's runs are grouped
// by pretraining seed (`group[r]`), `values[r]` is run r's score on this replicate's draw of test
// images. Draws the groups with replacement, then within each drawn group its runs with
// replacement, and returns the mean over drawn groups of their drawn runs' mean (a level with
// one member adds nothing: one seed has no spread to draw from). Keyed: the same key gives the
// same draw. DataError when the sizes differ or there are no runs.
//
// Calibration (tests/learn/bootstrap_test.cpp, simulated studies of two arms x 3 seeds on 150
// images with a known difference): where seed spread is of the size of the image-sampling spread,
// as in the studies, the 95 % interval holds the true difference in 95 % of studies, against
// 77 % for the images-only interval; without seed spread it errs wide (99 %), since a run's mean
// already holds its image noise and the image draw adds it again; where seeds dominate (seed std
// twice the image spread) it holds 90 % (images only: 51 %), since n seeds resampled give
// (n - 1) / n of their variance. Plain resampling is kept (no rescaling), so the replicates are
// the draws the report describes.
double hierarchical_mean(const std::vector<double>& values, const std::vector<int>& group, std::uint64_t key);

// The mean over groups of the group means (each pretraining seed weighs the same).
double grouped_mean(const std::vector<double>& values, const std::vector<int>& group);

struct KruskalWallis {
  double h = 0;       // tie-corrected H
  int dof = 0;        // groups - 1
  double p = 1;       // chi-square survival function of h at dof
  std::size_t n = 0;  // values in all groups
};
// Kruskal-Wallis H test over groups of at least one value each. DataError with fewer than two
// groups; h = 0, p = 1 when every value is tied.
KruskalWallis kruskal_wallis(const std::vector<std::vector<double>>& groups);

struct DunnPair {
  std::size_t a = 0, b = 0;  // group indices, a < b
  double z = 0;              // (mean rank a - mean rank b) / its standard error
  double p = 1;              // two-sided normal p
  double p_bonferroni = 1;   // min(1, p x the number of pairs)
};
// Dunn's test for every pair of groups, ranks pooled over all groups, tie-corrected variance.
std::vector<DunnPair> dunn_bonferroni(const std::vector<std::vector<double>>& groups);

}  // namespace timclr::study
