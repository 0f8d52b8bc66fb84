#include "liblearn/study/report_charts.hpp"

#include <algorithm>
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

void write_png_atomic(const std::filesystem::path& path, const cv::Mat& image) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", image, bytes)) fail({path.string()}, "PNG encoding failed");
  write_file_atomic(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace timclr::study
