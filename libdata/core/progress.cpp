#include "libdata/core/progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace timclr {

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
  done_ = 0;
  start_ = last_draw_ = std::chrono::steady_clock::now();
  finished_ = false;
}

void Progress::advance(std::size_t n) {
  done_ += n;
  if (interactive_) draw(false);
}

void Progress::draw(bool force) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto now = std::chrono::steady_clock::now();
  if (!force && now - last_draw_ < std::chrono::milliseconds(200)) return;
  last_draw_ = now;
  const double seconds = std::chrono::duration<double>(now - start_).count();
  const std::size_t done = done_.load();
  const double rate = seconds > 0 ? static_cast<double>(done) / seconds : 0.0;
  char eta[32] = "";
  if (total_ > 0 && rate > 0 && done <= total_) {
    std::snprintf(eta, sizeof eta, " ETA %.0f s", static_cast<double>(total_ - done) / rate);
  }
  if (total_ > 0) {
    std::fprintf(stderr, "\r%s: %zu/%zu %s  %.1f %s/s%s   ", label_.c_str(), done, total_, unit_.c_str(), rate,
                 unit_.c_str(), eta);
  } else {
    std::fprintf(stderr, "\r%s: %zu %s  %.1f %s/s   ", label_.c_str(), done, unit_.c_str(), rate, unit_.c_str());
  }
  std::fflush(stderr);
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const std::size_t done = done_.load();
  std::fprintf(stderr, "%s%s: %zu %s in %.2f s (%.1f %s/s)\n", interactive_ ? "\r" : "", label_.c_str(), done,
               unit_.c_str(), seconds, seconds > 0 ? static_cast<double>(done) / seconds : 0.0, unit_.c_str());
}

}  // namespace timclr
