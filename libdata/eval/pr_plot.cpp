// Precision-recall plot drawn with OpenCV primitives.
#include "libdata/eval/pr_plot.hpp"

#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"

namespace timclr::eval {

namespace {

constexpr int R = CocoMetrics::R, T = CocoMetrics::T;

// Mean precision over the categories that have ground truth, at threshold index t (< 0: all).
std::vector<double> mean_curve(const CocoMetrics& m, int t) {
  std::vector<double> curve(R, -1);
  for (int r = 0; r < R; ++r) {
    double sum = 0;
    int n = 0;
    for (int u = 0; u < T; ++u) {
      if (t >= 0 && u != t) continue;
      for (std::size_t k = 0; k < m.categories.size(); ++k) {
        const double p = m.precision_at(u, r, k, 0, CocoMetrics::M - 1);
        if (p > -1) sum += p, ++n;
      }
    }
    if (n) curve[r] = sum / n;
  }
  return curve;
}

struct Frame {
  cv::Rect area;
  cv::Point at(double recall, double precision) const {
    return {area.x + static_cast<int>(std::lround(recall * area.width)),
            area.y + area.height - static_cast<int>(std::lround(precision * area.height))};
  }
};

void polyline(cv::Mat& image, const Frame& f, const std::vector<double>& curve, const cv::Scalar& colour, int thick) {
  for (int r = 1; r < R; ++r) {
    if (curve[r - 1] < 0 || curve[r] < 0) continue;
    cv::line(image, f.at(coco_recall_points()[r - 1], curve[r - 1]), f.at(coco_recall_points()[r], curve[r]), colour,
             thick, cv::LINE_AA);
  }
}

void text(cv::Mat& image, const std::string& s, cv::Point at, double scale = 0.45,
          const cv::Scalar& colour = {20, 20, 20}) {
  cv::putText(image, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

void axes(cv::Mat& image, const Frame& f) {
  for (int i = 0; i <= 10; ++i) {
    const double v = i / 10.0;
    const cv::Scalar grid(225, 225, 225);
    cv::line(image, f.at(v, 0), f.at(v, 1), grid, 1);
    cv::line(image, f.at(0, v), f.at(1, v), grid, 1);
    char label[8];
    std::snprintf(label, sizeof label, "%.1f", v);
    text(image, label, f.at(v, 0) + cv::Point(-10, 18), 0.4);
    text(image, label, f.at(0, v) + cv::Point(-32, 4), 0.4);
  }
  cv::rectangle(image, f.area, {60, 60, 60}, 1);
  text(image, "recall", {f.area.x + f.area.width / 2 - 20, f.area.y + f.area.height + 36}, 0.5);
  text(image, "precision", {4, f.area.y - 10}, 0.5);
}

}  // namespace

cv::Mat draw_precision_recall(const CocoMetrics& m, const std::string& title, int width, int height) {
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const Frame f{cv::Rect(56, 48, width - 56 - 240, height - 48 - 50)};
  axes(image, f);
  text(image, title, {8, 22}, 0.55);
  for (std::size_t k = 0; k < m.categories.size() && m.categories.size() <= 30; ++k) {
    std::vector<double> curve(R);
    for (int r = 0; r < R; ++r) curve[r] = m.precision_at(0, r, k, 0, CocoMetrics::M - 1);
    polyline(image, f, curve, {215, 200, 190}, 1);
  }
  struct Series {
    const char* label;
    int t;
    cv::Scalar colour;
    double ap;
  };
  const Series series[] = {{"IoU 0.50", 0, {40, 40, 220}, m.stats[AP50]},
                           {"IoU 0.75", 5, {40, 160, 40}, m.stats[AP75]},
                           {"IoU 0.50:0.95", -1, {200, 90, 20}, m.stats[AP]}};
  int y = f.area.y + 10;
  for (const Series& s : series) {
    polyline(image, f, mean_curve(m, s.t), s.colour, 2);
    char label[64];
    std::snprintf(label, sizeof label, "%s AP %.3f", s.label, s.ap);
    cv::line(image, {f.area.x + f.area.width + 12, y - 4}, {f.area.x + f.area.width + 32, y - 4}, s.colour, 2);
    text(image, label, {f.area.x + f.area.width + 38, y});
    y += 22;
  }
  if (m.categories.size() <= 30) {
    cv::line(image, {f.area.x + f.area.width + 12, y - 4}, {f.area.x + f.area.width + 32, y - 4}, {215, 200, 190}, 1);
    text(image, "each category, 0.50", {f.area.x + f.area.width + 38, y});
  }
  return image;
}

void write_precision_recall_png(const std::filesystem::path& path, const CocoMetrics& metrics,
                                const std::string& title) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", draw_precision_recall(metrics, title), bytes)) fail({path.string()}, "PNG encoding failed");
  write_file_atomic(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace timclr::eval
