#pragma once
// Anchor sizes by k-means over box sizes with the IoU distance d = 1 − IoU(box, centroid)
// (YOLOv2's; box and centroid compared as if centred on each other). Deterministic: k-means++
// seeding from a seeded generator, then Lloyd iterations (each centroid the mean of its
// cluster) until no assignment changes or `iterations` is reached. The result is sorted by
// area, so the smallest three go to stride 8 and the largest three to stride 16.
#include <array>
#include <cstdint>
#include <vector>

namespace timclr::learn {

struct AnchorFit {
  std::vector<std::array<float, 2>> anchors;  // w, h, ascending area
  double mean_best_iou = 0;                   // mean over boxes of the IoU with its best anchor
  std::int64_t iterations = 0;
};

// `sizes`: w, h of every training box (pixels of the training size). DataError when there are
// fewer boxes than `k` or a size is not positive and finite.
AnchorFit fit_anchors(const std::vector<std::array<float, 2>>& sizes, int k = 6, std::uint64_t seed = 0,
                      int iterations = 300);

// The mean over boxes of the IoU with the best of `anchors`.
double mean_best_iou(const std::vector<std::array<float, 2>>& sizes, const std::vector<std::array<float, 2>>& anchors);

}  // namespace timclr::learn
