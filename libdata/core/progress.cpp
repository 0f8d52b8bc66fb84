#include "libdata/core/progress.hpp"

#include <unistd.h>

#include <cstdio>
#include <iomanip>
#include <sstream>

namespace timclr {

std::string clock_text(double seconds) {
  const auto s = static_cast<long long>(seconds < 0 ? 0 : seconds + 0.5);
  std::ostringstream o;
  o << s / 3600 << ":" << std::setw(2) << std::setfill('0') << (s / 60) % 60 << ":" << std::setw(2) << s % 60;
  return o.str();
}

Progress::Progress() : interactive_(isatty(fileno(stderr)) != 0) {}

Progress::Progress(const std::string& label, std::size_t total, const std::string& unit) : Progress() {
  begin(label, total, unit);
}

Progress::~Progress() {
  if (!finished_ && interactive_) std::fputs("\n", stderr);
}

void Progress::begin(const std::string& label, std::size_t total, const std::string& unit) {
  if (!finished_ && interactive_) std::fputs("\n", stderr);
  label_ = label;
  unit_ = unit;
  total_ = total;
  status_.clear();
  done_ = 0;
  skipped_ = 0;
  first_done_ = 0;
  start_ = last_draw_ = std::chrono::steady_clock::now();
  finished_ = false;
}

void Progress::skip(std::size_t n) {
  std::lock_guard<std::mutex> lock(mutex_);
  skipped_ += n;
  done_ += n;
}

void Progress::advance(std::size_t n) {
  done_ += n;
  draw(false);
}

void Progress::set_status(const std::string& status) {
  std::lock_guard<std::mutex> lock(mutex_);
  status_ = status;
}

std::string Progress::line() {
  std::lock_guard<std::mutex> lock(mutex_);
  return line_locked(std::chrono::steady_clock::now());
}

std::string Progress::line_locked(std::chrono::steady_clock::time_point now) const {
  const double seconds = std::chrono::duration<double>(now - start_).count();
  const std::size_t done = done_.load();
  const std::size_t counted = done - std::min(done, skipped_);
  const double rate = seconds > 0 ? static_cast<double>(counted) / seconds : 0.0;
  std::ostringstream o;
  o << label_ << ": " << done;
  if (total_ > 0) o << "/" << total_;
  o << " " << unit_;
  if (!status_.empty()) o << "  " << status_;
  char r[48];
  std::snprintf(r, sizeof r, "  %.*f %s/s", rate < 10 ? 2 : 1, rate, unit_.c_str());
  o << r;
  // The ETA takes the rate since the first item was done (the start-up before it, building a model
  // or opening a cache, is not the pace of the rest), once two more items have been done since.
  if (total_ > 0 && done < total_ && first_done_ > 0) {
    const std::size_t since = done - first_done_;
    const double elapsed = std::chrono::duration<double>(now - first_at_).count();
    if (since >= 2 && elapsed > 0)
      o << "  ETA " << clock_text(static_cast<double>(total_ - done) * elapsed / static_cast<double>(since));
    else
      o << "  ETA settling";
  }
  return o.str();
}

void Progress::draw(bool force) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto now = std::chrono::steady_clock::now();
  if (first_done_ == 0 && done_.load() > skipped_) {
    first_done_ = done_.load();
    first_at_ = now;
  }
  if (interactive_) {
    if (!force && now - last_draw_ < std::chrono::milliseconds(200)) return;
    last_draw_ = now;
    std::fprintf(stderr, "\r%s   ", line_locked(now).c_str());
  } else {
    if (log_interval_ <= 0 || std::chrono::duration<double>(now - last_draw_).count() < log_interval_) return;
    last_draw_ = now;
    std::fprintf(stderr, "%s\n", line_locked(now).c_str());
  }
  std::fflush(stderr);
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const std::size_t done = done_.load();
  const std::size_t counted = done - std::min(done, skipped_);
  const double rate = seconds > 0 ? static_cast<double>(counted) / seconds : 0.0;
  std::string what = std::to_string(counted) + " " + unit_;
  if (skipped_ > 0) what += " (" + std::to_string(done) + " with the " + std::to_string(skipped_) + " done before)";
  char took[32];
  if (seconds < 60) {
    std::snprintf(took, sizeof took, "%.2f s", seconds);
  } else {
    std::snprintf(took, sizeof took, "%s", clock_text(seconds).c_str());
  }
  std::fprintf(stderr, "%s%s: %s in %s (%.*f %s/s)\n", interactive_ ? "\r" : "", label_.c_str(), what.c_str(), took,
               rate < 10 ? 2 : 1, rate, unit_.c_str());
}

}  // namespace timclr
