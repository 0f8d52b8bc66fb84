#include "liblearn/deploy/postprocess.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace timclr::deploy {

std::vector<std::int64_t> nms(const float* b, const float* s, const std::int64_t* classes, std::int64_t n,
                              double iou_threshold) {
  const auto count = static_cast<std::size_t>(n);
  std::vector<std::int64_t> order(count);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::int64_t i, std::int64_t j) { return s[i] > s[j]; });
  const auto cls = [&](std::int64_t i) { return classes ? classes[i] : 0; };
  std::vector<std::int64_t> keep;
  std::vector<char> removed(count, 0);
  const auto area = [&](std::int64_t i) { return (b[4 * i + 2] - b[4 * i]) * (b[4 * i + 3] - b[4 * i + 1]); };
  for (std::size_t oi = 0; oi < count; ++oi) {
    const auto i = order[oi];
    if (removed[i]) continue;
    keep.push_back(i);
    const float ai = area(i);
    for (std::size_t oj = oi + 1; oj < count; ++oj) {
      const auto j = order[oj];
      if (removed[j] || cls(j) != cls(i)) continue;
      const float w = std::max(0.0f, std::min(b[4 * i + 2], b[4 * j + 2]) - std::max(b[4 * i], b[4 * j]));
      const float h = std::max(0.0f, std::min(b[4 * i + 3], b[4 * j + 3]) - std::max(b[4 * i + 1], b[4 * j + 1]));
      const float inter = w * h;
      const float iou = inter / (ai + area(j) - inter);
      if (iou > iou_threshold) removed[j] = 1;
    }
  }
  return keep;
}

std::vector<NetworkDetection> select_detections(const float* rows, std::int64_t n, std::int64_t classes,
                                                const NmsConfig& config) {
  const std::int64_t d = 5 + classes;
  // The threshold compared in float, as a tensor compared with a scalar is.
  const float threshold = static_cast<float>(config.score_threshold);
  std::vector<float> boxes, scores;
  std::vector<std::int64_t> cls;
  for (std::int64_t r = 0; r < n; ++r) {
    const float* row = rows + r * d;
    for (std::int64_t c = 0; c < classes; ++c) {
      const float score = row[4] * row[5 + c];
      if (!(score > threshold)) continue;
      const float half_w = row[2] / 2, half_h = row[3] / 2;
      boxes.insert(boxes.end(), {row[0] - half_w, row[1] - half_h, row[0] + half_w, row[1] + half_h});
      scores.push_back(score);
      cls.push_back(c);
    }
  }
  if (static_cast<std::int64_t>(scores.size()) > config.pre_nms) {
    // A stable top-k: by score descending, input order on ties; then back to input order.
    std::vector<std::size_t> order(scores.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) { return scores[i] > scores[j]; });
    order.resize(static_cast<std::size_t>(std::max<std::int64_t>(config.pre_nms, 0)));
    std::sort(order.begin(), order.end());
    std::vector<float> kept_boxes, kept_scores;
    std::vector<std::int64_t> kept_cls;
    for (const auto i : order) {
      kept_boxes.insert(kept_boxes.end(), boxes.begin() + 4 * i, boxes.begin() + 4 * i + 4);
      kept_scores.push_back(scores[i]);
      kept_cls.push_back(cls[i]);
    }
    boxes.swap(kept_boxes);
    scores.swap(kept_scores);
    cls.swap(kept_cls);
  }
  auto keep =
      nms(boxes.data(), scores.data(), cls.data(), static_cast<std::int64_t>(scores.size()), config.iou_threshold);
  if (static_cast<std::int64_t>(keep.size()) > config.max_detections)
    keep.resize(static_cast<std::size_t>(std::max<std::int64_t>(config.max_detections, 0)));
  std::vector<NetworkDetection> out;
  out.reserve(keep.size());
  for (const auto j : keep) {
    const float* bx = boxes.data() + 4 * j;
    out.push_back({bx[0], bx[1], bx[2], bx[3], scores[static_cast<std::size_t>(j)],
                   static_cast<int>(cls[static_cast<std::size_t>(j)])});
  }
  return out;
}

std::vector<float> decode(const std::vector<HeadMap>& maps, const std::vector<std::array<float, 2>>& anchors,
                          int anchors_per_scale, std::int64_t classes) {
  if (anchors.size() != maps.size() * static_cast<std::size_t>(anchors_per_scale))
    throw std::invalid_argument("decode: " + std::to_string(anchors.size()) + " anchors for " +
                                std::to_string(maps.size()) + " maps of " + std::to_string(anchors_per_scale));
  const std::int64_t d = 5 + classes;
  std::size_t total = 0;
  for (const auto& m : maps) total += static_cast<std::size_t>(anchors_per_scale) * m.height * m.width;
  std::vector<float> rows(total * static_cast<std::size_t>(d));
  const auto sigmoid = [](float x) { return 1.0f / (1.0f + std::exp(-x)); };
  float* out = rows.data();
  for (std::size_t s = 0; s < maps.size(); ++s) {
    const auto& m = maps[s];
    const std::size_t plane = static_cast<std::size_t>(m.height) * m.width;
    const auto stride = static_cast<float>(m.stride);
    for (int a = 0; a < anchors_per_scale; ++a) {
      const auto& anchor = anchors[s * anchors_per_scale + a];
      const float* field = m.data + static_cast<std::size_t>(a) * d * plane;  // field k at field + k plane
      for (int y = 0; y < m.height; ++y)
        for (int x = 0; x < m.width; ++x, out += d) {
          const std::size_t at = static_cast<std::size_t>(y) * m.width + x;
          const float tw = sigmoid(field[2 * plane + at]) * 2, th = sigmoid(field[3 * plane + at]) * 2;
          out[0] = (sigmoid(field[at]) * 2 - 0.5f + static_cast<float>(x)) * stride;
          out[1] = (sigmoid(field[plane + at]) * 2 - 0.5f + static_cast<float>(y)) * stride;
          out[2] = tw * tw * anchor[0];
          out[3] = th * th * anchor[1];
          for (std::int64_t k = 4; k < d; ++k) out[k] = sigmoid(field[static_cast<std::size_t>(k) * plane + at]);
        }
    }
  }
  return rows;
}

}  // namespace timclr::deploy
