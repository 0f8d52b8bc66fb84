#pragma once
// A progress line for long jobs: count, rate and ETA, redrawn in place on a terminal, silent
// when stderr is not a terminal (logs get only the final summary line). Thread-safe.
#include <atomic>
#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>

namespace timclr {

class Progress {
 public:
  // `total` may be 0 when unknown (no ETA then). `unit` names what is counted ("videos", "pairs").
  Progress(std::string label, std::size_t total, std::string unit);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void advance(std::size_t n = 1);
  // Prints the final "label: N unit in T s (R unit/s)" line, once, to stderr (also in logs).
  void finish();
  std::size_t count() const { return done_.load(); }
  // Forces terminal mode on or off (tests, --quiet).
  void set_interactive(bool on) { interactive_ = on; }

 private:
  void draw(bool force);
  std::string label_, unit_;
  std::size_t total_;
  std::atomic<std::size_t> done_{0};
  std::chrono::steady_clock::time_point start_, last_draw_;
  std::mutex mutex_;
  bool interactive_;
  bool finished_ = false;
};

}  // namespace timclr
