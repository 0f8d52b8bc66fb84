#include "liblearn/train/metrics_log.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"

namespace timclr::learn {

MetricsLog::MetricsLog(std::filesystem::path file, std::int64_t keep_through) : file_(std::move(file)) {
  std::string kept;
  if (keep_through > 0 && std::filesystem::exists(file_)) {
    std::ifstream in(file_);
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      nlohmann::json j;
      try {
        j = nlohmann::json::parse(line);
      } catch (const std::exception&) {
        break;  // a line cut by a kill: everything after it is after the checkpoint anyway
      }
      if (j.value("step", std::int64_t{0}) > keep_through) break;
      kept += line + "\n";
      records_.push_back(std::move(j));
    }
  }
  write_file_atomic(file_, kept);
  out_.open(file_, std::ios::app);
  if (!out_) throw DataError(file_.string() + ": cannot open for appending");
}

void MetricsLog::append(const nlohmann::json& record) {
  out_ << record.dump() << "\n";
  out_.flush();
  records_.push_back(record);
}

void plot_curve(const std::filesystem::path& png, const std::vector<nlohmann::json>& records, const std::string& key,
                const std::string& title) {
  const int w = 800, h = 480, left = 70, right = 20, top = 40, bottom = 50;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  std::vector<std::pair<double, double>> pts;
  for (const auto& r : records)
    if (r.contains(key) && r[key].is_number() && std::isfinite(r[key].get<double>()))
      pts.emplace_back(r.value("step", 0.0), r[key].get<double>());
  cv::putText(img, title, {left, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.6, {0, 0, 0}, 1, cv::LINE_AA);
  cv::rectangle(img, {left, top}, {w - right, h - bottom}, {0, 0, 0});
  if (!pts.empty()) {
    double x0 = pts.front().first, x1 = pts.back().first, y0 = pts[0].second, y1 = pts[0].second;
    for (const auto& p : pts) y0 = std::min(y0, p.second), y1 = std::max(y1, p.second);
    if (x1 <= x0) x1 = x0 + 1;
    if (y1 <= y0) y1 = y0 + 1e-6;
    const auto at = [&](double x, double y) {
      return cv::Point(left + static_cast<int>((x - x0) / (x1 - x0) * (w - left - right)),
                       h - bottom - static_cast<int>((y - y0) / (y1 - y0) * (h - top - bottom)));
    };
    for (std::size_t i = 1; i < pts.size(); ++i)
      cv::line(img, at(pts[i - 1].first, pts[i - 1].second), at(pts[i].first, pts[i].second), {230, 180, 150}, 1,
               cv::LINE_AA);
    const std::size_t win = std::max<std::size_t>(1, pts.size() / 20);  // moving average over 5 % of the run
    double sum = 0;
    cv::Point prev;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      sum += pts[i].second;
      if (i >= win) sum -= pts[i - win].second;
      const auto p = at(pts[i].first, sum / static_cast<double>(std::min(i + 1, win)));
      if (i) cv::line(img, prev, p, {160, 60, 0}, 2, cv::LINE_AA);
      prev = p;
    }
    char label[64];
    for (int k = 0; k <= 4; ++k) {
      const double y = y0 + (y1 - y0) * k / 4.0;
      std::snprintf(label, sizeof label, "%.4g", y);
      cv::putText(img, label, {5, at(x0, y).y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {0, 0, 0}, 1, cv::LINE_AA);
      const double x = x0 + (x1 - x0) * k / 4.0;
      std::snprintf(label, sizeof label, "%.0f", x);
      cv::putText(img, label, {at(x, y0).x - 10, h - bottom + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {0, 0, 0}, 1,
                  cv::LINE_AA);
    }
    cv::putText(img, "step", {w / 2 - 15, h - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 1, cv::LINE_AA);
  }
  std::vector<unsigned char> bytes;
  cv::imencode(".png", img, bytes);
  write_file_atomic(png, std::string(bytes.begin(), bytes.end()));
}

}  // namespace timclr::learn
