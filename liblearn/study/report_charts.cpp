#include "liblearn/study/report_charts.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"

namespace timclr::study {

namespace {

const cv::Scalar kInk(40, 40, 40), kGrid(225, 225, 225), kBar(196, 140, 70), kDot(30, 30, 200);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

void text(cv::Mat& m, const std::string& s, cv::Point at, double scale = 0.45, const cv::Scalar& color = kInk,
          int thickness = 1) {
  cv::putText(m, s, at, kFont, scale, color, thickness, cv::LINE_AA);
}

int text_width(const std::string& s, double scale = 0.45) {
  int base = 0;
  return cv::getTextSize(s, kFont, scale, 1, &base).width;
}

std::string fixed(double v, int digits = 3) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

}  // namespace

cv::Mat draw_arm_chart(const nlohmann::json& report) {
  const auto& arms = report.at("arms");
  int label_w = 0;
  double top = 0.05;
  for (const auto& a : arms) {
    label_w = std::max(label_w, text_width(a.at("label").get<std::string>()));
    if (a.contains("AP")) top = std::max(top, a["AP"]["mean"].get<double>() + a["AP"]["std"].get<double>());
    for (const auto& r : a.at("runs")) top = std::max(top, r.at("AP").get<double>());
  }
  top = std::min(1.0, std::ceil(top * 1.1 / 0.05) * 0.05);
  const int row = 34, left = label_w + 30, plot_w = 600, height = 90 + row * static_cast<int>(arms.size()) + 40;
  cv::Mat m(height, left + plot_w + 90, CV_8UC3, cv::Scalar(255, 255, 255));
  text(m, "COCO AP on the test split, per arm: mean +- std over runs (dots: runs)", {20, 30}, 0.55);
  text(m, "study " + report.value("study", std::string()), {20, 55}, 0.45);
  const int y0 = 75, y1 = y0 + row * static_cast<int>(arms.size());
  auto x_of = [&](double v) { return left + static_cast<int>(std::clamp(v / top, 0.0, 1.0) * plot_w); };
  for (int t = 0; t <= 10; ++t) {
    const double v = top * t / 10;
    cv::line(m, {x_of(v), y0}, {x_of(v), y1}, kGrid, 1);
    text(m, fixed(v, 2), {x_of(v) - 14, y1 + 18}, 0.4);
  }
  text(m, "AP", {left + plot_w / 2, y1 + 36}, 0.45);
  int i = 0;
  for (const auto& a : arms) {
    const int y = y0 + row * i++ + row / 2;
    const std::string label = a.at("label").get<std::string>();
    text(m, label, {left - 12 - text_width(label), y + 5});
    if (!a.contains("AP")) {
      text(m, "no finished run", {left + 6, y + 5}, 0.4);
      continue;
    }
    const double mean = a["AP"]["mean"], sd = a["AP"]["std"];
    cv::rectangle(m, {left, y - 10}, {x_of(mean), y + 10}, kBar, cv::FILLED);
    cv::line(m, {x_of(mean - sd), y}, {x_of(mean + sd), y}, kInk, 2);
    for (double v : {mean - sd, mean + sd}) cv::line(m, {x_of(v), y - 7}, {x_of(v), y + 7}, kInk, 2);
    for (const auto& r : a.at("runs")) cv::circle(m, {x_of(r.at("AP").get<double>()), y}, 3, kDot, cv::FILLED);
    text(m, fixed(mean) + " +- " + fixed(sd), {x_of(mean + sd) + 8, y + 5}, 0.4);
  }
  return m;
}

cv::Mat draw_factor_map(const nlohmann::json& report) {
  const auto& arms = report.at("arms");
  std::set<std::string> names;
  for (const auto& a : arms)
    if (a.contains("factors"))
      for (const auto& [name, _] : a["factors"].items()) names.insert(name);
  const std::vector<std::string> subsets(names.begin(), names.end());
  double lo = 1, hi = 0;
  for (const auto& a : arms)
    if (a.contains("factors"))
      for (const auto& [name, f] : a["factors"].items()) {
        lo = std::min(lo, f["AP"]["mean"].get<double>());
        hi = std::max(hi, f["AP"]["mean"].get<double>());
      }
  if (hi < lo) lo = 0, hi = 1;
  if (hi - lo < 1e-6) hi = lo + 1e-6;
  int label_w = 0, col_w = 60;
  for (const auto& a : arms) label_w = std::max(label_w, text_width(a.at("label").get<std::string>()));
  for (const auto& s : subsets) col_w = std::max(col_w, text_width(s, 0.38) + 10);
  // Wrapped into blocks of columns, each with its own header, so that the chart keeps a page's
  // width (at most 1400 px) however many subsets there are: one strip of 36 subsets was 2764 x 190.
  const int row = 30, left = label_w + 24, title = 44, header = 36, gap = 14, max_width = 1400;
  const int per_block = std::max(1, std::min(static_cast<int>(subsets.size()), (max_width - left - 20) / col_w));
  const int blocks = std::max(1, (static_cast<int>(subsets.size()) + per_block - 1) / per_block);
  const int block_h = header + row * static_cast<int>(arms.size()) + gap;
  const int width = std::max(left + col_w * per_block + 20, 520);
  cv::Mat m(title + blocks * block_h + 20, width, CV_8UC3, cv::Scalar(255, 255, 255));
  text(m, "mean AP per factor subset (rows: arms; colour from " + fixed(lo) + " to " + fixed(hi) + ")", {20, 28}, 0.5);
  cv::Mat ramp(1, 256, CV_8UC1);
  for (int v = 0; v < 256; ++v) ramp.at<std::uint8_t>(0, v) = static_cast<std::uint8_t>(v);
  cv::Mat colours;
  cv::applyColorMap(ramp, colours, cv::COLORMAP_VIRIDIS);
  for (int b = 0; b < blocks; ++b) {
    const int top = title + b * block_h;
    const std::size_t first = static_cast<std::size_t>(b * per_block);
    const std::size_t last = std::min(subsets.size(), first + static_cast<std::size_t>(per_block));
    for (std::size_t c = first; c < last; ++c)
      text(m, subsets[c], {left + col_w * static_cast<int>(c - first) + 4, top + header - 10}, 0.38);
    int r = 0;
    for (const auto& a : arms) {
      const int y = top + header + row * r++;
      const std::string label = a.at("label").get<std::string>();
      text(m, label, {left - 10 - text_width(label), y + row / 2 + 5});
      for (std::size_t c = first; c < last; ++c) {
        const cv::Rect cell(left + col_w * static_cast<int>(c - first), y, col_w - 2, row - 2);
        if (!a.contains("factors") || !a["factors"].contains(subsets[c])) {
          cv::rectangle(m, cell, kGrid, cv::FILLED);
          continue;
        }
        const double v = a["factors"][subsets[c]]["AP"]["mean"];
        const int level = std::clamp(static_cast<int>((v - lo) / (hi - lo) * 255), 0, 255);
        const auto bgr = colours.at<cv::Vec3b>(0, level);
        cv::rectangle(m, cell, cv::Scalar(bgr[0], bgr[1], bgr[2]), cv::FILLED);
        const cv::Scalar ink = level > 150 ? cv::Scalar(0, 0, 0) : cv::Scalar(255, 255, 255);
        text(m, fixed(v), {cell.x + 6, cell.y + row / 2 + 4}, 0.4, ink);
      }
    }
  }
  return m;
}

namespace {

// One line of a line chart: points (x, y) with optional whiskers [lo, hi] at each.
struct Series {
  std::string name;
  std::vector<std::array<double, 4>> points;  // x, y, lo, hi
};

// A distinct colour per series (tab10's hues, BGR).
cv::Scalar series_colour(std::size_t i) {
  static const cv::Scalar colours[] = {{180, 119, 31},  {14, 127, 255}, {44, 160, 44},   {40, 39, 214},
                                       {189, 103, 148}, {75, 86, 140},  {194, 119, 227}, {127, 127, 127},
                                       {34, 189, 188},  {207, 190, 23}};
  return colours[i % 10];
}

// Axes, a zero line where 0 is in range, the series as lines with dots and whiskers, a legend
// on the right. `log_x` spaces x by its logarithm (label budgets).
cv::Mat line_chart(const std::string& title, const std::string& x_name, const std::string& y_name,
                   const std::vector<Series>& series, bool log_x) {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  int legend_w = 0;
  for (const auto& s : series) {
    legend_w = std::max(legend_w, text_width(s.name, 0.4));
    for (const auto& p : s.points) {
      x0 = std::min(x0, p[0]), x1 = std::max(x1, p[0]);
      y0 = std::min({y0, p[1], p[2]}), y1 = std::max({y1, p[1], p[3]});
    }
  }
  if (x1 < x0) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  if (x1 - x0 < 1e-9) x1 = x0 + 1;
  const double pad = std::max(1e-3, (y1 - y0) * 0.08);
  y0 -= pad, y1 += pad;
  const auto fx = [&](double x) { return log_x ? std::log(std::max(x, 1e-9)) : x; };
  const int left = 70, top = 50, plot_w = 640, plot_h = 360;
  cv::Mat m(top + plot_h + 60, left + plot_w + legend_w + 60, CV_8UC3, cv::Scalar(255, 255, 255));
  text(m, title, {20, 28}, 0.5);
  const auto px = [&](double x) {
    return left + 24 + static_cast<int>((fx(x) - fx(x0)) / std::max(1e-12, fx(x1) - fx(x0)) * (plot_w - 48));
  };
  const auto py = [&](double y) { return top + plot_h - static_cast<int>((y - y0) / (y1 - y0) * plot_h); };
  for (int t = 0; t <= 5; ++t) {
    const double y = y0 + (y1 - y0) * t / 5;
    cv::line(m, {left, py(y)}, {left + plot_w, py(y)}, kGrid, 1);
    text(m, fixed(y), {8, py(y) + 4}, 0.38);
  }
  std::set<double> xs;
  for (const auto& s : series)
    for (const auto& p : s.points) xs.insert(p[0]);
  int last_label = -1000;
  for (double x : xs) {
    if (px(x) - last_label < 40) continue;
    last_label = px(x);
    const std::string label = x == std::floor(x) ? std::to_string(static_cast<long long>(x)) : fixed(x, 2);
    text(m, label, {px(x) - text_width(label, 0.38) / 2, top + plot_h + 18}, 0.38);
  }
  text(m, x_name, {left + plot_w / 2 - text_width(x_name) / 2, top + plot_h + 40});
  text(m, y_name, {8, top - 10}, 0.4);
  if (y0 < 0 && y1 > 0) cv::line(m, {left, py(0)}, {left + plot_w, py(0)}, kInk, 1);
  cv::rectangle(m, {left, top}, {left + plot_w, top + plot_h}, kInk, 1);
  for (std::size_t i = 0; i < series.size(); ++i) {
    const auto colour = series_colour(i);
    const auto& pts = series[i].points;
    for (std::size_t k = 0; k < pts.size(); ++k) {
      const cv::Point at(px(pts[k][0]), py(pts[k][1]));
      if (k > 0) cv::line(m, {px(pts[k - 1][0]), py(pts[k - 1][1])}, at, colour, 2, cv::LINE_AA);
      if (pts[k][2] != pts[k][3]) cv::line(m, {at.x, py(pts[k][2])}, {at.x, py(pts[k][3])}, colour, 1);
      cv::circle(m, at, 3, colour, cv::FILLED);
    }
    const int ly = top + 10 + 20 * static_cast<int>(i);
    cv::line(m, {left + plot_w + 16, ly - 4}, {left + plot_w + 36, ly - 4}, colour, 2);
    text(m, series[i].name, {left + plot_w + 42, ly}, 0.4);
  }
  return m;
}

}  // namespace

cv::Mat draw_val_curves(const nlohmann::json& report) {
  std::vector<Series> series;
  for (const auto& a : report.at("arms")) {
    if (!a.contains("val_curve")) continue;
    Series s{a.at("name").get<std::string>(), {}};
    for (const auto& p : a["val_curve"]) {
      const double mean = p.at("mean"), sd = p.at("std");
      s.points.push_back({p.at("step").get<double>(), mean, mean - sd, mean + sd});
    }
    series.push_back(std::move(s));
  }
  return line_chart("val AP against the finetune step (mean +- std over each arm's runs), study " +
                        report.value("study", std::string()),
                    "optimiser step", "val AP", series, false);
}

cv::Mat draw_budget_chart(const nlohmann::json& report) {
  std::vector<Series> series;
  for (const auto& a : report.at("arms")) {
    if (!a.value("budgeted", false) || !a.contains("vs_baseline")) continue;
    // Differences to the study's baseline only (a probe's own baseline is another axis).
    const std::string baseline = report.value("baseline", std::string());
    if (a["vs_baseline"].value("arm_base", baseline) != baseline) continue;
    // "all": the train split's size.
    std::size_t budget = a.value("budget", std::size_t{0});
    if (budget == 0) budget = report.value("train_images", std::size_t{0});
    if (budget == 0) continue;
    const std::string base = a.value("base", a.at("name").get<std::string>());
    auto it = std::find_if(series.begin(), series.end(), [&](const Series& s) { return s.name == base; });
    if (it == series.end()) {
      series.push_back({base, {}});
      it = series.end() - 1;
    }
    const auto& d = a["vs_baseline"]["AP"];
    const double v = d.at("difference");
    const double lo = d.contains("ci95") ? d["ci95"][0].get<double>() : v;
    const double hi = d.contains("ci95") ? d["ci95"][1].get<double>() : v;
    it->points.push_back({static_cast<double>(budget), v, lo, hi});
  }
  for (auto& s : series) std::sort(s.points.begin(), s.points.end());
  return line_chart(
      "AP - baseline AP per label budget (hierarchical 95 % intervals), study " + report.value("study", std::string()),
      "labelled train images", "delta AP", series, true);
}

void write_png_atomic(const std::filesystem::path& path, const cv::Mat& image) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", image, bytes)) fail({path.string()}, "PNG encoding failed");
  write_file_atomic(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace timclr::study
