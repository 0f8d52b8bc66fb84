#include "liblearn/train/metrics_log.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"

namespace timclr::learn {

namespace fs = std::filesystem;

std::vector<std::string> csv_columns(const nlohmann::json& record) {
  std::vector<std::string> columns;
  for (const auto* first : {"step", "epoch", "loss", "lr"})
    if (record.contains(first)) columns.emplace_back(first);
  for (const auto& [k, _] : record.items())  // nlohmann's objects iterate in name order
    if (std::find(columns.begin(), columns.end(), k) == columns.end()) columns.push_back(k);
  return columns;
}

namespace {

std::string csv_cell(const nlohmann::json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) {
    const auto s = v.get<std::string>();
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string q = "\"";
    for (const char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
  }
  if (v.is_number_float() && !std::isfinite(v.get<double>())) return std::isnan(v.get<double>()) ? "nan" : "inf";
  return v.dump();
}

std::string csv_header(const std::vector<std::string>& columns) {
  std::string h;
  for (std::size_t i = 0; i < columns.size(); ++i) h += (i ? "," : "") + columns[i];
  return h + "\n";
}

}  // namespace

MetricsLog::MetricsLog(fs::path file, std::int64_t keep_through)
    : file_(std::move(file)), csv_file_(fs::path(file_).replace_extension(".csv")) {
  std::string kept;
  if (keep_through > 0 && fs::exists(file_)) {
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
  std::ostringstream csv;
  if (!records_.empty()) {
    columns_ = csv_columns(records_.front());
    csv << csv_header(columns_);
    for (const auto& r : records_) write_csv_row(csv, r);
  }
  write_file_atomic(file_, kept);
  write_file_atomic(csv_file_, csv.str());
  out_.open(file_, std::ios::app);
  if (!out_) throw DataError(file_.string() + ": cannot open for appending");
  csv_.open(csv_file_, std::ios::app);
  if (!csv_) throw DataError(csv_file_.string() + ": cannot open for appending");
}

void MetricsLog::write_csv_row(std::ostream& out, const nlohmann::json& record) const {
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    if (i) out << ",";
    if (record.contains(columns_[i])) out << csv_cell(record[columns_[i]]);
  }
  out << "\n";
}

void MetricsLog::append(const nlohmann::json& record) {
  out_ << record.dump() << "\n";
  out_.flush();
  if (columns_.empty()) {
    columns_ = csv_columns(record);
    csv_ << csv_header(columns_);
  }
  write_csv_row(csv_, record);
  csv_.flush();
  records_.push_back(record);
}

namespace {

using Series = std::vector<std::pair<double, double>>;

Series series(const std::vector<nlohmann::json>& records, const std::string& key) {
  Series pts;
  for (const auto& r : records)
    if (r.contains(key) && r[key].is_number() && std::isfinite(r[key].get<double>()))
      pts.emplace_back(r.value("step", 0.0), r[key].get<double>());
  return pts;
}

Series moving_average(const Series& pts, std::size_t win) {
  Series out;
  double sum = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    sum += pts[i].second;
    if (i >= win) sum -= pts[i - win].second;
    out.emplace_back(pts[i].first, sum / static_cast<double>(std::min(i + 1, win)));
  }
  return out;
}

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale = 0.4, cv::Scalar colour = {0, 0, 0}) {
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

std::string number(double v) {
  char s[32];
  std::snprintf(s, sizeof s, "%.3g", v);
  return s;
}

// One panel: a box, a shared x range (steps), and a left (and optionally right) y range.
struct Panel {
  cv::Rect box;
  double x0, x1;
  double y0 = 0, y1 = 1;
  cv::Point at(double x, double y, double lo, double hi) const {
    const double fx = (x - x0) / (x1 - x0), fy = (y - lo) / (hi - lo);
    return {box.x + static_cast<int>(fx * box.width), box.y + box.height - static_cast<int>(fy * box.height)};
  }
};

void range_of(const std::vector<const Series*>& all, double& lo, double& hi) {
  bool any = false;
  for (const auto* s : all)
    for (const auto& [_, y] : *s) {
      lo = any ? std::min(lo, y) : y;
      hi = any ? std::max(hi, y) : y;
      any = true;
    }
  if (!any) lo = 0, hi = 1;
  if (hi <= lo) hi = lo + (lo == 0 ? 1e-6 : std::abs(lo) * 1e-3);
}

void draw_series(cv::Mat& img, const Panel& p, const Series& s, double lo, double hi, cv::Scalar colour, int width,
                 bool dots = false) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto q = p.at(s[i].first, s[i].second, lo, hi);
    if (i) cv::line(img, p.at(s[i - 1].first, s[i - 1].second, lo, hi), q, colour, width, cv::LINE_AA);
    if (dots) cv::circle(img, q, 3, colour, cv::FILLED, cv::LINE_AA);
  }
}

void y_ticks(cv::Mat& img, const Panel& p, double lo, double hi, bool right) {
  for (int k = 0; k <= 4; ++k) {
    const double y = lo + (hi - lo) * k / 4.0;
    const auto q = p.at(p.x0, y, lo, hi);
    text(img, number(y), {right ? p.box.x + p.box.width + 5 : 5, q.y + 4});
  }
}

}  // namespace

void plot_training(const fs::path& png, const std::vector<nlohmann::json>& records,
                   const std::vector<nlohmann::json>& validation, const TrainingPlot& plot) {
  const int w = 900, h = 620, left = 75, right = 75;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  text(img, plot.title, {left, 22}, 0.6);
  const auto loss = series(records, "loss");
  const auto lr = series(records, "lr");
  const auto val = series(validation, "AP");
  double x0 = 0, x1 = 1;
  {
    Series all_x = loss;
    all_x.insert(all_x.end(), val.begin(), val.end());
    if (!all_x.empty()) {
      x0 = all_x.front().first, x1 = x0;
      for (const auto& [x, _] : all_x) x0 = std::min(x0, x), x1 = std::max(x1, x);
    }
    if (x1 <= x0) x1 = x0 + 1;
  }
  Panel top{cv::Rect(left, 40, w - left - right, 330), x0, x1};
  Panel bottom{cv::Rect(left, 420, w - left - right, 150), x0, x1};
  cv::rectangle(img, top.box, {0, 0, 0});
  cv::rectangle(img, bottom.box, {0, 0, 0});

  // Top: loss and its terms.
  const std::size_t win = std::max<std::size_t>(1, loss.size() / 20);  // moving average over 5 % of the run
  std::vector<Series> terms;
  for (const auto& t : plot.terms) terms.push_back(moving_average(series(records, t), win));
  std::vector<const Series*> shown{&loss};
  for (const auto& t : terms) shown.push_back(&t);
  double lo = 0, hi = 1;
  range_of(shown, lo, hi);
  const cv::Scalar palette[] = {{40, 120, 220}, {60, 160, 60}, {180, 60, 160}, {30, 180, 200}, {120, 120, 120}};
  draw_series(img, top, loss, lo, hi, {230, 190, 160}, 1);
  draw_series(img, top, moving_average(loss, win), lo, hi, {160, 60, 0}, 2);
  int legend_y = top.box.y + 16;
  const int legend_x = top.box.x + top.box.width - 190;
  text(img, "loss (moving average)", {legend_x, legend_y}, 0.4, {160, 60, 0});
  for (std::size_t i = 0; i < terms.size(); ++i) {
    const auto colour = palette[i % 5];
    draw_series(img, top, terms[i], lo, hi, colour, 1);
    legend_y += 16;
    text(img, plot.terms[i], {legend_x, legend_y}, 0.4, colour);
  }
  y_ticks(img, top, lo, hi, false);
  text(img, "loss", {top.box.x + 6, top.box.y + 16}, 0.45);

  // Bottom: learning rate (left axis) and validation AP (right axis).
  double llo = 0, lhi = 1;
  range_of({&lr}, llo, lhi);
  llo = std::min(llo, 0.0);
  draw_series(img, bottom, lr, llo, lhi, {0, 0, 0}, 1);
  y_ticks(img, bottom, llo, lhi, false);
  text(img, "lr", {bottom.box.x + 6, bottom.box.y + 16}, 0.45);
  if (!val.empty()) {
    double vlo = 0, vhi = 1;
    range_of({&val}, vlo, vhi);
    vlo = std::min(vlo, 0.0);
    draw_series(img, bottom, val, vlo, vhi, {0, 0, 200}, 2, true);
    y_ticks(img, bottom, vlo, vhi, true);
    text(img, "val AP", {bottom.box.x + bottom.box.width + 5, bottom.box.y - 6}, 0.45, {0, 0, 200});
  }
  for (int k = 0; k <= 4; ++k) {
    const double x = x0 + (x1 - x0) * k / 4.0;
    char label[32];
    std::snprintf(label, sizeof label, "%.0f", x);
    for (const auto* p : {&top, &bottom}) text(img, label, {p->at(x, 0, 0, 1).x - 10, p->box.y + p->box.height + 16});
  }
  text(img, "step", {w / 2 - 15, h - 14}, 0.5);
  std::vector<unsigned char> bytes;
  cv::imencode(".png", img, bytes);
  write_file_atomic(png, std::string(bytes.begin(), bytes.end()));
}

}  // namespace timclr::learn
