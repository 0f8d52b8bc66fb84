// CocoEvaluator: pycocotools' evaluateImg (per image, category, area range) and accumulate
// (per category, area range, maxDets), written from the rules in the header.
#include "libdata/eval/coco_evaluator.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <unordered_map>
#include <unordered_set>

#include "libdata/core/error.hpp"

namespace timclr::eval {

namespace {

constexpr int T = CocoMetrics::T, R = CocoMetrics::R, A = CocoMetrics::A, M = CocoMetrics::M;
// pycocotools' areaRng: all, small, medium, large (1e5 ** 2 as the open end).
constexpr double kAreaRange[A][2] = {{0, 1e10}, {0, 32 * 32}, {32 * 32, 96 * 96}, {96 * 96, 1e10}};
constexpr std::size_t kMaxDets[M] = {1, 10, 100};

std::string at(const char* what, std::size_t index) { return std::string(what) + "[" + std::to_string(index) + "]"; }

bool finite_box(const CocoBox& b) {
  return std::isfinite(b.x) && std::isfinite(b.y) && std::isfinite(b.w) && std::isfinite(b.h);
}

// The bbox IoU of pycocotools' maskApi (bbIou): a crowd's union is the detection's area.
double box_iou(const CocoBox& d, const CocoBox& g, bool crowd) {
  const double w = std::min(d.x + d.w, g.x + g.w) - std::max(d.x, g.x);
  if (w <= 0) return 0;
  const double h = std::min(d.y + d.h, g.y + g.h) - std::max(d.y, g.y);
  if (h <= 0) return 0;
  const double inter = w * h, da = d.w * d.h;
  const double uni = crowd ? da : da + g.w * g.h - inter;
  return inter / uni;
}

bool outside(double area, int a) { return area < kAreaRange[a][0] || area > kAreaRange[a][1]; }

// One image and category: ground-truth and detection indices (detections in input order).
struct Cell {
  std::vector<std::size_t> gt, dt;
  bool empty() const { return gt.empty() && dt.empty(); }
};

// evaluateImg's result for one image, category and area range, detections in score order.
struct ImageResult {
  std::vector<double> scores;       // at most 100
  std::vector<std::uint8_t> match;  // [t * D + d]: 1 = matched
  std::vector<std::uint8_t> ignore;
  std::size_t counted_gt = 0;  // non-ignored ground truth
};

class CellEvaluation {
 public:
  CellEvaluation(const Cell& cell, const CocoGroundTruthSet& gt, const std::vector<CocoDetection>& dets)
      : gt_(gt), dets_(dets), gts_(cell.gt) {
    dts_ = cell.dt;
    std::stable_sort(dts_.begin(), dts_.end(),
                     [&](std::size_t a, std::size_t b) { return dets[a].score > dets[b].score; });
    if (dts_.size() > kMaxDets[M - 1]) dts_.resize(kMaxDets[M - 1]);
    iou_.resize(dts_.size() * gts_.size());
    for (std::size_t d = 0; d < dts_.size(); ++d)
      for (std::size_t g = 0; g < gts_.size(); ++g) {
        const CocoGroundTruth& truth = gt.annotations[gts_[g]];
        iou_[d * gts_.size() + g] = box_iou(dets[dts_[d]].box, truth.box, truth.crowd);
      }
  }

  ImageResult evaluate(int a) const {
    const std::size_t G = gts_.size(), D = dts_.size();
    std::vector<std::uint8_t> ignored(G);
    for (std::size_t g = 0; g < G; ++g) {
      const CocoGroundTruth& truth = gt_.annotations[gts_[g]];
      ignored[g] = truth.crowd || outside(truth.area, a);
    }
    std::vector<std::size_t> order(G);  // positions in gts_, non-ignored first, stable
    for (std::size_t g = 0; g < G; ++g) order[g] = g;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return ignored[x] < ignored[y]; });

    ImageResult r;
    r.match.assign(T * D, 0);
    r.ignore.assign(T * D, 0);
    for (std::size_t d = 0; d < D; ++d) r.scores.push_back(dets_[dts_[d]].score);
    for (std::size_t g = 0; g < G; ++g) r.counted_gt += ignored[g] ? 0 : 1;
    std::vector<std::uint8_t> taken(G);
    for (int t = 0; t < T; ++t) {
      std::fill(taken.begin(), taken.end(), 0);
      for (std::size_t d = 0; d < D; ++d) {
        const long m = best_match(d, t, order, ignored, taken);
        if (m < 0) continue;
        r.ignore[t * D + d] = ignored[order[m]];
        r.match[t * D + d] = 1;
        taken[m] = 1;
      }
    }
    for (std::size_t d = 0; d < D; ++d) {
      const CocoBox& b = dets_[dts_[d]].box;
      if (!outside(b.w * b.h, a)) continue;
      for (int t = 0; t < T; ++t)
        if (!r.match[t * D + d]) r.ignore[t * D + d] = 1;
    }
    return r;
  }

 private:
  // Position in `order` of the ground truth detection d takes at threshold t, or -1.
  long best_match(std::size_t d, int t, const std::vector<std::size_t>& order, const std::vector<std::uint8_t>& ignored,
                  const std::vector<std::uint8_t>& taken) const {
    double best = std::min(coco_iou_thresholds()[t], 1 - 1e-10);
    long m = -1;
    for (std::size_t j = 0; j < order.size(); ++j) {
      const std::size_t g = order[j];
      if (taken[j] && !gt_.annotations[gts_[g]].crowd) continue;
      if (m > -1 && !ignored[order[m]] && ignored[g]) break;  // never trade a real match for an ignored one
      const double iou = iou_[d * gts_.size() + g];
      if (iou < best) continue;
      best = iou;
      m = static_cast<long>(j);
    }
    return m;
  }

  const CocoGroundTruthSet& gt_;
  const std::vector<CocoDetection>& dets_;
  std::vector<std::size_t> gts_, dts_;
  std::vector<double> iou_;  // [d * G + g], g in gts_ order
};

struct Curve {
  double recall = 0;
  std::array<double, R> precision{};
};

// accumulate for one category, area range and maxDets over the images' results.
bool accumulate(const std::vector<const ImageResult*>& images, std::size_t max_dets, std::vector<Curve>& out) {
  std::size_t counted = 0;
  struct Entry {
    double score;
    const ImageResult* image;
    std::size_t d;
  };
  std::vector<Entry> entries;
  for (const ImageResult* r : images) {
    counted += r->counted_gt;
    for (std::size_t d = 0; d < std::min(max_dets, r->scores.size()); ++d) entries.push_back({r->scores[d], r, d});
  }
  if (images.empty() || counted == 0) return false;
  std::stable_sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) { return a.score > b.score; });
  const std::size_t n = entries.size();
  std::vector<double> rc(n), pr(n);
  out.assign(T, Curve{});
  for (int t = 0; t < T; ++t) {
    double tp = 0, fp = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const ImageResult& r = *entries[i].image;
      const std::size_t cell = t * r.scores.size() + entries[i].d;
      if (!r.ignore[cell]) (r.match[cell] ? tp : fp) += 1;
      rc[i] = tp / static_cast<double>(counted);
      pr[i] = tp / (fp + tp + DBL_EPSILON);
    }
    out[t].recall = n ? rc[n - 1] : 0;
    for (std::size_t i = n; i-- > 1;)
      if (pr[i] > pr[i - 1]) pr[i - 1] = pr[i];
    for (int k = 0; k < R; ++k) {
      const std::size_t i = std::lower_bound(rc.begin(), rc.end(), coco_recall_points()[k]) - rc.begin();
      if (i >= n) break;  // past the last recall: precision stays 0
      out[t].precision[k] = pr[i];
    }
  }
  return true;
}

void check_ground_truth(const CocoGroundTruthSet& gt) {
  std::unordered_set<std::int64_t> images(gt.image_ids.begin(), gt.image_ids.end()), categories, ids;
  if (images.size() != gt.image_ids.size()) fail("ground truth: duplicate image id");
  for (std::size_t k = 0; k < gt.categories.size(); ++k)
    if (!categories.insert(gt.categories[k].id).second)
      fail("ground truth: " + at("categories", k) + ": duplicate category id " + std::to_string(gt.categories[k].id));
  for (std::size_t k = 0; k < gt.annotations.size(); ++k) {
    const CocoGroundTruth& a = gt.annotations[k];
    const std::string where = "ground truth: " + at("annotations", k) + " (id " + std::to_string(a.id) + "): ";
    if (a.id == 0) fail(where + "annotation id 0 is read as 'unmatched' by pycocotools; number annotations from 1");
    if (!ids.insert(a.id).second) fail(where + "duplicate annotation id");
    if (!images.count(a.image_id)) fail(where + "image_id " + std::to_string(a.image_id) + " is not in images");
    if (!categories.count(a.category_id))
      fail(where + "category_id " + std::to_string(a.category_id) + " is not in categories");
    if (!finite_box(a.box) || a.box.w < 0 || a.box.h < 0) fail(where + "bbox must be 4 finite numbers with w, h >= 0");
    if (!std::isfinite(a.area) || a.area < 0) fail(where + "area must be a finite number >= 0");
  }
}

}  // namespace

const std::array<double, CocoMetrics::T>& coco_iou_thresholds() {
  static const std::array<double, T> v = [] {
    std::array<double, T> out{};
    const double step = (0.95 - 0.5) / (T - 1);  // numpy.linspace: i * step + start, last = stop
    for (int i = 0; i < T; ++i) out[i] = i * step + 0.5;
    out[T - 1] = 0.95;
    return out;
  }();
  return v;
}

const std::array<double, CocoMetrics::R>& coco_recall_points() {
  static const std::array<double, R> v = [] {
    std::array<double, R> out{};
    const double step = 1.0 / (R - 1);
    for (int i = 0; i < R; ++i) out[i] = i * step;
    out[R - 1] = 1.0;
    return out;
  }();
  return v;
}

double CocoMetrics::precision_at(int t, int r, std::size_t k, int a, int m) const {
  return precision[(((t * R + r) * categories.size() + k) * A + a) * M + m];
}

double CocoMetrics::recall_at(int t, std::size_t k, int a, int m) const {
  return recall[((t * categories.size() + k) * A + a) * M + m];
}

double CocoMetrics::category_ap(std::size_t k, int t) const {
  double sum = 0;
  int n = 0;
  for (int u = 0; u < T; ++u) {
    if (t >= 0 && u != t) continue;
    for (int r = 0; r < R; ++r) {
      const double p = precision_at(u, r, k, 0, M - 1);
      if (p > -1) sum += p, ++n;
    }
  }
  return n ? sum / n : -1;
}

CocoEvaluator::CocoEvaluator(CocoGroundTruthSet gt) : gt_(std::move(gt)) {
  check_ground_truth(gt_);
  std::sort(gt_.image_ids.begin(), gt_.image_ids.end());
  std::stable_sort(gt_.categories.begin(), gt_.categories.end(),
                   [](const CocoCategory& a, const CocoCategory& b) { return a.id < b.id; });
}

CocoMetrics CocoEvaluator::evaluate(const std::vector<CocoDetection>& detections,
                                    const std::vector<std::int64_t>& images) const {
  std::unordered_map<std::int64_t, std::size_t> image_index, category_index;
  for (std::size_t k = 0; k < gt_.categories.size(); ++k) category_index[gt_.categories[k].id] = k;
  std::vector<std::int64_t> subset = images.empty() ? gt_.image_ids : images;
  std::sort(subset.begin(), subset.end());
  subset.erase(std::unique(subset.begin(), subset.end()), subset.end());
  for (std::int64_t id : subset)
    if (!std::binary_search(gt_.image_ids.begin(), gt_.image_ids.end(), id))
      fail("image subset: image id " + std::to_string(id) + " is not in the ground truth");
  for (std::size_t i = 0; i < subset.size(); ++i) image_index[subset[i]] = i;

  const std::size_t I = subset.size(), K = gt_.categories.size();
  std::vector<Cell> cells(I * K);
  for (std::size_t k = 0; k < gt_.annotations.size(); ++k) {
    const CocoGroundTruth& a = gt_.annotations[k];
    auto it = image_index.find(a.image_id);
    if (it != image_index.end()) cells[category_index.at(a.category_id) * I + it->second].gt.push_back(k);
  }
  CocoMetrics out;
  for (std::size_t k = 0; k < detections.size(); ++k) {
    const CocoDetection& d = detections[k];
    const std::string where = at("detections", k) + ": ";
    if (!std::binary_search(gt_.image_ids.begin(), gt_.image_ids.end(), d.image_id))
      fail(where + "image_id " + std::to_string(d.image_id) + " is not in the ground truth's images");
    auto cat = category_index.find(d.category_id);
    if (cat == category_index.end())
      fail(where + "category_id " + std::to_string(d.category_id) + " is not in the ground truth's categories");
    if (!finite_box(d.box) || d.box.w < 0 || d.box.h < 0) fail(where + "bbox must be 4 finite numbers with w, h >= 0");
    if (!std::isfinite(d.score)) fail(where + "score must be a finite number");
    auto it = image_index.find(d.image_id);
    if (it == image_index.end()) continue;  // outside the subset
    cells[cat->second * I + it->second].dt.push_back(k);
    ++out.detections;
  }

  out.categories = gt_.categories;
  out.images = I;
  out.precision.assign(T * R * K * A * M, -1.0);
  out.recall.assign(T * K * A * M, -1.0);
  std::vector<std::array<ImageResult, A>> results;
  std::vector<Curve> curves;
  for (std::size_t k = 0; k < K; ++k) {
    results.clear();
    for (std::size_t i = 0; i < I; ++i) {
      const Cell& cell = cells[k * I + i];
      if (cell.empty()) continue;
      const CellEvaluation eval(cell, gt_, detections);
      results.push_back({eval.evaluate(0), eval.evaluate(1), eval.evaluate(2), eval.evaluate(3)});
    }
    for (int a = 0; a < A; ++a) {
      std::vector<const ImageResult*> per_image;
      per_image.reserve(results.size());
      for (const auto& r : results) per_image.push_back(&r[a]);
      for (int m = 0; m < M; ++m) {
        if (!accumulate(per_image, kMaxDets[m], curves)) continue;
        for (int t = 0; t < T; ++t) {
          out.recall[((t * K + k) * A + a) * M + m] = curves[t].recall;
          for (int r = 0; r < R; ++r) out.precision[(((t * R + r) * K + k) * A + a) * M + m] = curves[t].precision[r];
        }
      }
    }
  }
  summarize(out);
  return out;
}

}  // namespace timclr::eval
