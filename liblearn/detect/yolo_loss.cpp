#include "liblearn/detect/yolo_loss.hpp"

#include <algorithm>
#include <cmath>

#include "libdata/core/error.hpp"
#include "liblearn/train/precision.hpp"

namespace timclr::learn {

namespace {

double wh_iou(double w, double h, double aw, double ah) {
  const double inter = std::min(w, aw) * std::min(h, ah);
  return inter / (w * h + aw * ah - inter);
}

torch::Tensor longs(const std::vector<std::int64_t>& v) {
  return torch::tensor(v, torch::kLong).view({static_cast<std::int64_t>(v.size())});
}

}  // namespace

std::array<ScaleTargets, kDetectionScales> build_targets(
    const torch::Tensor& boxes, const std::vector<std::array<float, 2>>& anchors,
    const std::array<std::array<std::int64_t, 2>, kDetectionScales>& grids, const YoloLossConfig& config) {
  if (anchors.size() != kAnchorsPerScale * kDetectionScales) throw DataError("build_targets: 6 anchors expected");
  const auto rows = boxes.to(torch::kCPU, torch::kFloat).contiguous();
  if (rows.dim() != 2 || (rows.size(0) > 0 && rows.size(1) != 6))
    throw DataError("build_targets: boxes must be [K, 6]");
  const auto r = rows.accessor<float, 2>();
  struct Lists {
    std::vector<std::int64_t> b, a, gy, gx, cls;
    std::vector<float> box, anchor;
  };
  std::array<Lists, kDetectionScales> lists;
  for (std::int64_t k = 0; k < rows.size(0); ++k) {
    const double cx = r[k][2], cy = r[k][3], w = r[k][4], h = r[k][5];
    if (!(w > 0 && h > 0)) continue;
    std::size_t best = 0;
    double best_iou = -1;
    for (std::size_t j = 0; j < anchors.size(); ++j) {
      const double iou = wh_iou(w, h, anchors[j][0], anchors[j][1]);
      if (iou > best_iou) best_iou = iou, best = j;
    }
    for (std::size_t j = 0; j < anchors.size(); ++j) {
      const double aw = anchors[j][0], ah = anchors[j][1];
      const double ratio = std::max({w / aw, aw / w, h / ah, ah / h});
      if (ratio >= 4.0) continue;
      if (j != best && !(wh_iou(w, h, aw, ah) > config.anchor_iou)) continue;
      const int s = static_cast<int>(j) / kAnchorsPerScale;
      const double stride = kDetectionStrides[s];
      const auto gh = grids[s][0], gw = grids[s][1];
      const double x = cx / stride, y = cy / stride;
      const auto cell_x = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(x)), 0, gw - 1);
      const auto cell_y = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(y)), 0, gh - 1);
      std::vector<std::array<std::int64_t, 2>> cells{{cell_x, cell_y}};
      if (config.neighbour_cells) {
        const double fx = x - cell_x, fy = y - cell_y;
        const std::int64_t nx = fx < 0.5 ? cell_x - 1 : cell_x + 1, ny = fy < 0.5 ? cell_y - 1 : cell_y + 1;
        // Only where the neighbour can still reach the centre (offset strictly inside -0.5..1.5).
        if (nx >= 0 && nx < gw && fx != 0.5 && std::abs(x - nx - 0.5) < 1.0) cells.push_back({nx, cell_y});
        if (ny >= 0 && ny < gh && fy != 0.5 && std::abs(y - ny - 0.5) < 1.0) cells.push_back({cell_x, ny});
      }
      auto& l = lists[s];
      for (const auto& [gx, gy] : cells) {
        l.b.push_back(static_cast<std::int64_t>(r[k][0]));
        l.a.push_back(static_cast<std::int64_t>(j % kAnchorsPerScale));
        l.gx.push_back(gx);
        l.gy.push_back(gy);
        l.cls.push_back(static_cast<std::int64_t>(r[k][1]));
        l.box.insert(l.box.end(), {static_cast<float>(x - gx), static_cast<float>(y - gy),
                                   static_cast<float>(w / stride), static_cast<float>(h / stride)});
        l.anchor.insert(l.anchor.end(), {static_cast<float>(aw / stride), static_cast<float>(ah / stride)});
      }
    }
  }
  std::array<ScaleTargets, kDetectionScales> out;
  for (int s = 0; s < kDetectionScales; ++s) {
    const auto& l = lists[s];
    const auto p = static_cast<std::int64_t>(l.b.size());
    out[s].batch = longs(l.b);
    out[s].anchor = longs(l.a);
    out[s].gy = longs(l.gy);
    out[s].gx = longs(l.gx);
    out[s].cls = longs(l.cls);
    out[s].box = torch::tensor(l.box, torch::kFloat).view({p, 4});
    out[s].anchor_wh = torch::tensor(l.anchor, torch::kFloat).view({p, 2});
  }
  return out;
}

torch::Tensor complete_iou(const torch::Tensor& a, const torch::Tensor& b) {
  constexpr double eps = 1e-7;
  const auto ax1 = a.select(1, 0) - a.select(1, 2) / 2, ax2 = a.select(1, 0) + a.select(1, 2) / 2;
  const auto ay1 = a.select(1, 1) - a.select(1, 3) / 2, ay2 = a.select(1, 1) + a.select(1, 3) / 2;
  const auto bx1 = b.select(1, 0) - b.select(1, 2) / 2, bx2 = b.select(1, 0) + b.select(1, 2) / 2;
  const auto by1 = b.select(1, 1) - b.select(1, 3) / 2, by2 = b.select(1, 1) + b.select(1, 3) / 2;
  const auto iw = (torch::min(ax2, bx2) - torch::max(ax1, bx1)).clamp_min(0);
  const auto ih = (torch::min(ay2, by2) - torch::max(ay1, by1)).clamp_min(0);
  const auto inter = iw * ih;
  const auto wa = a.select(1, 2), ha = a.select(1, 3), wb = b.select(1, 2), hb = b.select(1, 3);
  const auto uni = wa * ha + wb * hb - inter + eps;
  const auto iou = inter / uni;
  // Enclosing box diagonal and centre distance (DIoU), aspect term v with its trade-off alpha.
  const auto cw = torch::max(ax2, bx2) - torch::min(ax1, bx1), ch = torch::max(ay2, by2) - torch::min(ay1, by1);
  const auto c2 = cw.pow(2) + ch.pow(2) + eps;
  const auto rho2 = (a.select(1, 0) - b.select(1, 0)).pow(2) + (a.select(1, 1) - b.select(1, 1)).pow(2);
  const auto v = (4 / (M_PI * M_PI)) * (torch::atan(wb / (hb + eps)) - torch::atan(wa / (ha + eps))).pow(2);
  torch::Tensor alpha;
  {
    torch::NoGradGuard no_grad;
    // (1 - iou) first: 1 + eps rounds to 1 in float32, and a perfect box would divide by 0.
    alpha = v / ((1 - iou) + v + eps);
  }
  return iou - (rho2 / c2 + v * alpha);
}

YoloLoss yolo_loss(const DetectorOutput& out, const torch::Tensor& boxes,
                   const std::vector<std::array<float, 2>>& anchors, const YoloLossConfig& config) {
  // In float32 whatever the forward's autocast (train/precision.hpp).
  const FullPrecision fp32;
  std::array<torch::Tensor, kDetectionScales> maps;
  std::array<std::array<std::int64_t, 2>, kDetectionScales> grids{};
  for (int s = 0; s < kDetectionScales; ++s) {
    maps[s] = as_float32(out.maps[s]);
    grids[s] = {maps[s].size(2), maps[s].size(3)};
  }
  const auto targets = build_targets(boxes, anchors, grids, config);
  const auto device = maps[0].device();
  auto zero = torch::zeros({}, maps[0].options());
  torch::Tensor lbox = zero, lobj = zero, lcls = zero;
  YoloLoss result;
  for (int s = 0; s < kDetectionScales; ++s) {
    const auto& map = maps[s];
    const auto& t = targets[s];
    auto tobj = torch::zeros({map.size(0), map.size(1), map.size(2), map.size(3)}, map.options());
    const auto p = t.batch.size(0);
    result.positives += p;
    if (p > 0) {
      const auto b = t.batch.to(device), a = t.anchor.to(device), gy = t.gy.to(device), gx = t.gx.to(device);
      const auto pred = map.index({b, a, gy, gx});  // [P, 5 + C]
      const auto xy = pred.narrow(1, 0, 2).sigmoid() * 2 - 0.5;
      const auto wh = (pred.narrow(1, 2, 2).sigmoid() * 2).pow(2) * t.anchor_wh.to(device);
      const auto ciou = complete_iou(torch::cat({xy, wh}, 1), t.box.to(device));
      lbox = lbox + (1 - ciou).mean();
      tobj.index_put_({b, a, gy, gx}, ciou.detach().clamp_min(0).to(map.dtype()));
      const auto logits = pred.narrow(1, 5, map.size(4) - 5);
      const auto onehot = torch::zeros_like(logits).scatter_(1, t.cls.to(device).unsqueeze(1), 1.0);
      lcls = lcls + torch::binary_cross_entropy_with_logits(logits, onehot);
    }
    lobj = lobj + config.balance[s] * torch::binary_cross_entropy_with_logits(map.select(4, 4), tobj);
  }
  const double k = 1.5 * config.loss_scale;
  result.box = (config.box_weight * lbox).detach();
  result.obj = (config.obj_weight * lobj).detach();
  result.cls = (config.cls_weight * lcls).detach();
  result.total = k * (config.box_weight * lbox + config.obj_weight * lobj + config.cls_weight * lcls);
  return result;
}

torch::Tensor decode(const DetectorOutput& out, const std::vector<std::array<float, 2>>& anchors) {
  std::vector<torch::Tensor> parts;
  for (int s = 0; s < kDetectionScales; ++s) {
    const auto& map = out.maps[s];
    const auto B = map.size(0), H = map.size(2), W = map.size(3), D = map.size(4);
    const double stride = kDetectionStrides[s];
    const auto opts = map.options();
    const auto gy = torch::arange(H, opts).view({1, 1, H, 1});
    const auto gx = torch::arange(W, opts).view({1, 1, 1, W});
    std::vector<float> wh;
    for (int a = 0; a < kAnchorsPerScale; ++a)
      wh.insert(wh.end(), {anchors[s * kAnchorsPerScale + a][0], anchors[s * kAnchorsPerScale + a][1]});
    const auto anchor =
        torch::tensor(wh, torch::kFloat).to(map.device(), map.scalar_type()).view({1, kAnchorsPerScale, 1, 1, 2});
    const auto sig = map.sigmoid();
    const auto cx = (sig.select(4, 0) * 2 - 0.5 + gx) * stride;
    const auto cy = (sig.select(4, 1) * 2 - 0.5 + gy) * stride;
    const auto size = (sig.narrow(4, 2, 2) * 2).pow(2) * anchor;
    const auto rows = torch::cat({cx.unsqueeze(4), cy.unsqueeze(4), size, sig.narrow(4, 4, D - 4)}, 4);
    parts.push_back(rows.view({B, -1, D}));
  }
  return torch::cat(parts, 1);
}

}  // namespace timclr::learn
