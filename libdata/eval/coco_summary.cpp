// pycocotools' summarize: the 12 means and their printed lines.
#include <cstdio>
#include <stdexcept>

#include "libdata/eval/coco_evaluator.hpp"

namespace timclr::eval {

namespace {

constexpr int T = CocoMetrics::T, R = CocoMetrics::R;

// numpy's pairwise summation (blocks of 8 partial sums up to 128 values, halves beyond), so
// that the means round as numpy.mean's do.
double pairwise_sum(const double* a, std::size_t n) {
  if (n < 8) {
    double s = 0;
    for (std::size_t i = 0; i < n; ++i) s += a[i];
    return s;
  }
  if (n <= 128) {
    double r[8];
    for (int j = 0; j < 8; ++j) r[j] = a[j];
    std::size_t i = 8;
    for (; i < n - n % 8; i += 8)
      for (int j = 0; j < 8; ++j) r[j] += a[i + j];
    double s = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
    for (; i < n; ++i) s += a[i];
    return s;
  }
  std::size_t half = n / 2;
  half -= half % 8;
  return pairwise_sum(a, half) + pairwise_sum(a + half, n - half);
}

// numpy.mean of the values > -1 (np.add.reduce starts from the first value).
double mean_of_valid(const std::vector<double>& values) {
  std::vector<double> v;
  for (double x : values)
    if (x > -1) v.push_back(x);
  if (v.empty()) return -1;
  return (v[0] + pairwise_sum(v.data() + 1, v.size() - 1)) / static_cast<double>(v.size());
}

int threshold_index(double iou) {
  for (int t = 0; t < T; ++t)
    if (coco_iou_thresholds()[t] == iou) return t;
  throw std::logic_error("IoU threshold not among the evaluated ones");
}

// One summary number: precision (ap) or recall, at one threshold index or all (t < 0).
double stat(const CocoMetrics& m, bool ap, int t, int a, int md) {
  std::vector<double> v;
  const std::size_t K = m.categories.size();
  for (int u = 0; u < T; ++u) {
    if (t >= 0 && u != t) continue;
    if (ap) {
      for (int r = 0; r < R; ++r)
        for (std::size_t k = 0; k < K; ++k) v.push_back(m.precision_at(u, r, k, a, md));
    } else {
      for (std::size_t k = 0; k < K; ++k) v.push_back(m.recall_at(u, k, a, md));
    }
  }
  return mean_of_valid(v);
}

struct Line {
  bool ap;
  double iou;  // 0 = 0.50:0.95
  int area, max_dets;
};
constexpr Line kLines[kCocoStats] = {{true, 0, 0, 2},  {true, 0.5, 0, 2}, {true, 0.75, 0, 2}, {true, 0, 1, 2},
                                     {true, 0, 2, 2},  {true, 0, 3, 2},   {false, 0, 0, 0},   {false, 0, 0, 1},
                                     {false, 0, 0, 2}, {false, 0, 1, 2},  {false, 0, 2, 2},   {false, 0, 3, 2}};
constexpr const char* kAreaName[4] = {"all", "small", "medium", "large"};
constexpr int kMaxDets[3] = {1, 10, 100};
constexpr const char* kStatName[kCocoStats] = {"AP",  "AP50", "AP75",  "APs", "APm", "APl",
                                               "AR1", "AR10", "AR100", "ARs", "ARm", "ARl"};

}  // namespace

const char* coco_stat_name(int stat) { return kStatName[stat]; }

void summarize(CocoMetrics& m) {
  for (int s = 0; s < kCocoStats; ++s) {
    const Line& l = kLines[s];
    m.stats[s] = stat(m, l.ap, l.iou == 0 ? -1 : threshold_index(l.iou), l.area, l.max_dets);
  }
}

std::string coco_summary(const CocoMetrics& m) {
  std::string out;
  char line[160];
  for (int s = 0; s < kCocoStats; ++s) {
    const Line& l = kLines[s];
    char iou[16];
    if (l.iou == 0)
      std::snprintf(iou, sizeof iou, "%0.2f:%0.2f", coco_iou_thresholds()[0], coco_iou_thresholds()[T - 1]);
    else
      std::snprintf(iou, sizeof iou, "%0.2f", l.iou);
    std::snprintf(line, sizeof line, " %-18s %s @[ IoU=%-9s | area=%6s | maxDets=%3d ] = %0.3f\n",
                  l.ap ? "Average Precision" : "Average Recall", l.ap ? "(AP)" : "(AR)", iou, kAreaName[l.area],
                  kMaxDets[l.max_dets], m.stats[s]);
    out += line;
  }
  return out;
}

}  // namespace timclr::eval
