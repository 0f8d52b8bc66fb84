#include "liblearn/study/statistics.hpp"

#include <algorithm>
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <numeric>

#include "libdata/core/error.hpp"
#include "libdata/core/random.hpp"

namespace timclr::study {

namespace {

// Run indices per group, groups in the order they first appear.
std::vector<std::vector<std::size_t>> runs_by_group(const std::vector<double>& values, const std::vector<int>& group) {
  if (values.size() != group.size())
    throw DataError("hierarchical bootstrap: " + std::to_string(values.size()) + " values for " +
                    std::to_string(group.size()) + " groups");
  if (values.empty()) throw DataError("hierarchical bootstrap: no runs");
  std::vector<int> ids;
  std::vector<std::vector<std::size_t>> out;
  for (std::size_t r = 0; r < group.size(); ++r) {
    const auto it = std::find(ids.begin(), ids.end(), group[r]);
    if (it == ids.end()) {
      ids.push_back(group[r]);
      out.push_back({r});
    } else {
      out[static_cast<std::size_t>(it - ids.begin())].push_back(r);
    }
  }
  return out;
}

double mean_over(const std::vector<double>& values, const std::vector<std::size_t>& runs) {
  double sum = 0;
  for (std::size_t r : runs) sum += values[r];
  return sum / static_cast<double>(runs.size());
}

}  // namespace

double grouped_mean(const std::vector<double>& values, const std::vector<int>& group) {
  const auto groups = runs_by_group(values, group);
  double sum = 0;
  for (const auto& g : groups) sum += mean_over(values, g);
  return sum / static_cast<double>(groups.size());
}

double hierarchical_mean(const std::vector<double>& values, const std::vector<int>& group, std::uint64_t key) {
  const auto groups = runs_by_group(values, group);
  const std::size_t count = groups.size();
  double centre = 0;
  for (const auto& g : groups) centre += mean_over(values, g);
  centre /= static_cast<double>(count);
  KeyedRandom random(key);
  double deviation = 0;
  for (std::size_t j = 0; j < count; ++j) {
    const auto g = static_cast<std::size_t>(random.modulo(count));
    const auto& runs = groups[g];
    double drawn = 0;
    for (std::size_t k = 0; k < runs.size(); ++k) drawn += values[runs[random.modulo(runs.size())]];
    drawn /= static_cast<double>(runs.size());
    deviation += drawn - centre;
  }
  return centre + deviation / static_cast<double>(count);
}

Spread spread(const std::vector<double>& values) {
  Spread s;
  s.n = values.size();
  if (s.n == 0) return s;
  s.mean = std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(s.n);
  if (s.n < 2) return s;
  double ss = 0;
  for (double v : values) ss += (v - s.mean) * (v - s.mean);
  s.std = std::sqrt(ss / static_cast<double>(s.n - 1));
  return s;
}

double quantile(std::vector<double> values, double q) {
  if (values.empty()) fail("quantile of an empty sample");
  std::sort(values.begin(), values.end());
  const double at = std::clamp(q, 0.0, 1.0) * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(at));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (values[hi] - values[lo]) * (at - static_cast<double>(lo));
}

std::vector<double> average_ranks(const std::vector<double>& values) {
  std::vector<std::size_t> order(values.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return values[a] < values[b]; });
  std::vector<double> ranks(values.size());
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    while (j + 1 < order.size() && values[order[j + 1]] == values[order[i]]) ++j;
    const double rank = (static_cast<double>(i) + static_cast<double>(j)) / 2.0 + 1.0;
    for (std::size_t k = i; k <= j; ++k) ranks[order[k]] = rank;
    i = j + 1;
  }
  return ranks;
}

namespace {

struct Pooled {
  std::vector<double> mean_rank;  // per group
  std::vector<std::size_t> sizes;
  std::size_t n = 0;
  double ties = 0;  // sum over tie groups of t^3 - t
};

Pooled pool(const std::vector<std::vector<double>>& groups) {
  if (groups.size() < 2) fail("a rank test needs at least two groups, got " + std::to_string(groups.size()));
  Pooled p;
  std::vector<double> all;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    if (groups[g].empty()) fail("a rank test needs a value in every group (group " + std::to_string(g) + " is empty)");
    all.insert(all.end(), groups[g].begin(), groups[g].end());
    p.sizes.push_back(groups[g].size());
  }
  p.n = all.size();
  const auto ranks = average_ranks(all);
  std::size_t at = 0;
  for (const auto& g : groups) {
    double sum = 0;
    for (std::size_t i = 0; i < g.size(); ++i) sum += ranks[at++];
    p.mean_rank.push_back(sum / static_cast<double>(g.size()));
  }
  std::vector<double> sorted = all;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < sorted.size();) {
    std::size_t j = i;
    while (j < sorted.size() && sorted[j] == sorted[i]) ++j;
    const auto t = static_cast<double>(j - i);
    p.ties += t * t * t - t;
    i = j;
  }
  return p;
}

}  // namespace

KruskalWallis kruskal_wallis(const std::vector<std::vector<double>>& groups) {
  const Pooled p = pool(groups);
  KruskalWallis r;
  r.n = p.n;
  r.dof = static_cast<int>(groups.size()) - 1;
  const auto n = static_cast<double>(p.n);
  double sum = 0;
  for (std::size_t g = 0; g < groups.size(); ++g)
    sum += static_cast<double>(p.sizes[g]) * p.mean_rank[g] * p.mean_rank[g];
  const double h = 12.0 / (n * (n + 1)) * sum - 3 * (n + 1);
  const double correction = 1 - p.ties / (n * n * n - n);
  if (correction <= 0) return r;  // every value tied
  r.h = std::max(0.0, h / correction);
  r.p = boost::math::cdf(boost::math::complement(boost::math::chi_squared(r.dof), r.h));
  return r;
}

std::vector<DunnPair> dunn_bonferroni(const std::vector<std::vector<double>>& groups) {
  const Pooled p = pool(groups);
  const auto n = static_cast<double>(p.n);
  const double variance = n * (n + 1) / 12.0 - p.ties / (12.0 * (n - 1));
  const std::size_t k = groups.size(), pairs = k * (k - 1) / 2;
  const boost::math::normal normal;
  std::vector<DunnPair> out;
  for (std::size_t a = 0; a < k; ++a)
    for (std::size_t b = a + 1; b < k; ++b) {
      DunnPair d;
      d.a = a;
      d.b = b;
      const double se =
          std::sqrt(variance * (1.0 / static_cast<double>(p.sizes[a]) + 1.0 / static_cast<double>(p.sizes[b])));
      if (se > 0) {
        d.z = (p.mean_rank[a] - p.mean_rank[b]) / se;
        d.p = 2 * boost::math::cdf(boost::math::complement(normal, std::fabs(d.z)));
      }
      d.p_bonferroni = std::min(1.0, d.p * static_cast<double>(pairs));
      out.push_back(d);
    }
  return out;
}

}  // namespace timclr::study
