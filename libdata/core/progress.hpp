#pragma once
// The terminal progress sink: count, rate and ETA redrawn in place on a terminal, silent while
// stderr is not a terminal (logs get only the final summary line). Thread-safe. The tools hand
// one to the library's long jobs; library code never makes one itself.
#include <atomic>
#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>

#include "libdata/core/progress_sink.hpp"

namespace timclr {

class Progress : public ProgressSink {
 public:
  // A sink whose jobs are announced by begin().
  Progress();
  // Begun at once: `total` may be 0 when unknown (no ETA then). `unit` names what is counted.
  Progress(const std::string& label, std::size_t total, const std::string& unit);
  ~Progress() override;
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // Starts a new job line (a job left unfinished, e.g. by an error, gets its line ended first).
  void begin(const std::string& label, std::size_t total, const std::string& unit) override;
  void advance(std::size_t n = 1) override;
  // Prints the final "label: N unit in T s (R unit/s)" line, once per job, to stderr (also in logs).
  void finish() override;
  std::size_t count() const { return done_.load(); }
  // Forces terminal mode on or off (tests, --quiet).
  void set_interactive(bool on) { interactive_ = on; }

 private:
  void draw(bool force);
  std::string label_, unit_;
  std::size_t total_ = 0;
  std::atomic<std::size_t> done_{0};
  std::chrono::steady_clock::time_point start_, last_draw_;
  std::mutex mutex_;
  bool interactive_;
  bool finished_ = true;
};

}  // namespace timclr
