#include "liblearn/detect/anchors.hpp"

#include <algorithm>
#include <cmath>

#include "libdata/core/error.hpp"
#include "libdata/core/random.hpp"

namespace timclr::learn {

namespace {

double iou(const std::array<float, 2>& a, const std::array<float, 2>& b) {
  const double inter = std::min<double>(a[0], b[0]) * std::min<double>(a[1], b[1]);
  return inter / (static_cast<double>(a[0]) * a[1] + static_cast<double>(b[0]) * b[1] - inter);
}

std::size_t nearest(const std::array<float, 2>& box, const std::vector<std::array<float, 2>>& centroids) {
  std::size_t best = 0;
  double best_iou = -1;
  for (std::size_t c = 0; c < centroids.size(); ++c) {
    const double v = iou(box, centroids[c]);
    if (v > best_iou) best_iou = v, best = c;
  }
  return best;
}

}  // namespace

double mean_best_iou(const std::vector<std::array<float, 2>>& sizes, const std::vector<std::array<float, 2>>& anchors) {
  if (sizes.empty() || anchors.empty()) return 0;
  double sum = 0;
  for (const auto& s : sizes) sum += iou(s, anchors[nearest(s, anchors)]);
  return sum / static_cast<double>(sizes.size());
}

AnchorFit fit_anchors(const std::vector<std::array<float, 2>>& sizes, int k, std::uint64_t seed, int iterations) {
  if (k < 1) throw DataError("anchors: k must be at least 1");
  if (sizes.size() < static_cast<std::size_t>(k))
    throw DataError("anchors: " + std::to_string(sizes.size()) + " boxes, fewer than the " + std::to_string(k) +
                    " anchors to fit");
  for (std::size_t i = 0; i < sizes.size(); ++i)
    if (!(sizes[i][0] > 0 && sizes[i][1] > 0 && std::isfinite(sizes[i][0]) && std::isfinite(sizes[i][1])))
      throw DataError("anchors: box " + std::to_string(i) + " has a size that is not positive and finite");
  // k-means++: each next centroid drawn with probability proportional to its distance squared.
  SplitMix64 rng(seed);
  std::vector<std::array<float, 2>> centroids{sizes[rng.next() % sizes.size()]};
  std::vector<double> d(sizes.size());
  while (centroids.size() < static_cast<std::size_t>(k)) {
    double total = 0;
    for (std::size_t i = 0; i < sizes.size(); ++i) {
      const double dist = 1 - iou(sizes[i], centroids[nearest(sizes[i], centroids)]);
      d[i] = dist * dist;
      total += d[i];
    }
    std::size_t pick = 0;
    if (total > 0) {
      double u = rng.uniform() * total;
      for (pick = 0; pick + 1 < sizes.size() && u >= d[pick]; ++pick) u -= d[pick];
    } else {
      pick = rng.next() % sizes.size();  // every box already sits on a centroid
    }
    centroids.push_back(sizes[pick]);
  }
  std::vector<std::size_t> assign(sizes.size(), k);
  AnchorFit fit;
  for (fit.iterations = 0; fit.iterations < iterations; ++fit.iterations) {
    bool changed = false;
    for (std::size_t i = 0; i < sizes.size(); ++i) {
      const auto c = nearest(sizes[i], centroids);
      changed = changed || c != assign[i];
      assign[i] = c;
    }
    if (!changed) break;
    std::vector<std::array<double, 3>> sum(centroids.size(), {0, 0, 0});
    for (std::size_t i = 0; i < sizes.size(); ++i) {
      sum[assign[i]][0] += sizes[i][0];
      sum[assign[i]][1] += sizes[i][1];
      sum[assign[i]][2] += 1;
    }
    for (std::size_t c = 0; c < centroids.size(); ++c)
      if (sum[c][2] > 0)
        centroids[c] = {static_cast<float>(sum[c][0] / sum[c][2]), static_cast<float>(sum[c][1] / sum[c][2])};
  }
  std::sort(centroids.begin(), centroids.end(), [](const auto& a, const auto& b) { return a[0] * a[1] < b[0] * b[1]; });
  fit.anchors = centroids;
  fit.mean_best_iou = mean_best_iou(sizes, centroids);
  return fit;
}

}  // namespace timclr::learn
