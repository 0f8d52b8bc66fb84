#include "liblearn/detect/nms.hpp"

#include <algorithm>
#include <numeric>

namespace timclr::learn {

torch::Tensor nms(const torch::Tensor& boxes_in, const torch::Tensor& scores_in, double iou_threshold,
                  const torch::Tensor& classes_in) {
  const auto boxes = boxes_in.to(torch::kCPU, torch::kFloat).contiguous();
  const auto scores = scores_in.to(torch::kCPU, torch::kFloat).contiguous();
  const auto n = boxes.size(0);
  std::vector<std::int64_t> cls(static_cast<std::size_t>(n), 0);
  if (classes_in.defined()) {
    const auto c = classes_in.to(torch::kCPU, torch::kLong).contiguous();
    std::copy(c.data_ptr<std::int64_t>(), c.data_ptr<std::int64_t>() + n, cls.begin());
  }
  const float* b = boxes.data_ptr<float>();
  const float* s = scores.data_ptr<float>();
  std::vector<std::int64_t> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::int64_t i, std::int64_t j) { return s[i] > s[j]; });
  std::vector<std::int64_t> keep;
  std::vector<char> removed(static_cast<std::size_t>(n), 0);
  const auto area = [&](std::int64_t i) { return (b[4 * i + 2] - b[4 * i]) * (b[4 * i + 3] - b[4 * i + 1]); };
  for (std::size_t oi = 0; oi < order.size(); ++oi) {
    const auto i = order[oi];
    if (removed[i]) continue;
    keep.push_back(i);
    const float ai = area(i);
    for (std::size_t oj = oi + 1; oj < order.size(); ++oj) {
      const auto j = order[oj];
      if (removed[j] || cls[j] != cls[i]) continue;
      const float w = std::max(0.0f, std::min(b[4 * i + 2], b[4 * j + 2]) - std::max(b[4 * i], b[4 * j]));
      const float h = std::max(0.0f, std::min(b[4 * i + 3], b[4 * j + 3]) - std::max(b[4 * i + 1], b[4 * j + 1]));
      const float inter = w * h;
      const float iou = inter / (ai + area(j) - inter);
      if (iou > iou_threshold) removed[j] = 1;
    }
  }
  return torch::tensor(keep, torch::kLong).view({static_cast<std::int64_t>(keep.size())});
}

std::vector<Detection> select_detections(const torch::Tensor& rows_in, const NmsConfig& config) {
  const auto rows = rows_in.to(torch::kCPU, torch::kFloat).contiguous();
  const auto classes = rows.size(1) - 5;
  // Candidates: (row, class) pairs above the score threshold.
  const auto scores = rows.narrow(1, 4, 1) * rows.narrow(1, 5, classes);  // [N, C]
  const auto hits = (scores > config.score_threshold).nonzero();          // [M, 2] row-major order
  if (hits.size(0) == 0) return {};
  const auto row = hits.select(1, 0), cls = hits.select(1, 1);
  auto score = scores.index({row, cls});
  const auto cxcywh = rows.index({row}).narrow(1, 0, 4);
  auto xyxy = torch::cat(
      {cxcywh.narrow(1, 0, 2) - cxcywh.narrow(1, 2, 2) / 2, cxcywh.narrow(1, 0, 2) + cxcywh.narrow(1, 2, 2) / 2}, 1);
  torch::Tensor cand_cls = cls;
  if (score.size(0) > config.pre_nms) {
    // A stable top-k: sort by score descending keeping input order on ties.
    std::vector<std::int64_t> order(static_cast<std::size_t>(score.size(0)));
    std::iota(order.begin(), order.end(), 0);
    const float* sp = score.data_ptr<float>();
    std::stable_sort(order.begin(), order.end(), [&](std::int64_t i, std::int64_t j) { return sp[i] > sp[j]; });
    order.resize(static_cast<std::size_t>(config.pre_nms));
    std::sort(order.begin(), order.end());  // back to input order, so ties stay as they were
    const auto idx = torch::tensor(order, torch::kLong);
    score = score.index({idx});
    xyxy = xyxy.index({idx});
    cand_cls = cand_cls.index({idx});
  }
  auto keep = nms(xyxy, score, config.iou_threshold, cand_cls);
  if (keep.size(0) > config.max_detections) keep = keep.narrow(0, 0, config.max_detections);
  std::vector<Detection> out;
  const auto k = keep.accessor<std::int64_t, 1>();
  const auto bx = xyxy.accessor<float, 2>();
  const auto sc = score.accessor<float, 1>();
  const auto cc = cand_cls.contiguous();
  for (std::int64_t i = 0; i < keep.size(0); ++i) {
    const auto j = k[i];
    out.push_back({bx[j][0], bx[j][1], bx[j][2], bx[j][3], sc[j], static_cast<int>(cc[j].item<std::int64_t>())});
  }
  return out;
}

}  // namespace timclr::learn
