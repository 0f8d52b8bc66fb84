#pragma once
// The progress sink of long jobs: count, rate, ETA (h:mm:ss) and an optional status text
// (a training run's epoch, loss and lr). The ETA is the pace since the first item was done, shown
// once two more are done ("ETA settling" before): the start-up before the first item (a model
// built, a cache opened, the first step's allocations) made the first lines' ETA 15x too long.
//  - On a terminal the line is redrawn in place, at most 5 times a second.
//  - Elsewhere (a log, a Slurm output file) a plain line is printed every log interval
//    (30 s by default; set_log_interval, `--log-every`), so that a log shows a long job moving.
//  - finish() prints the final "label: N unit in h:mm:ss (R unit/s)" line once per job.
// Thread-safe. The tools hand one to the library's long jobs; library code never makes one
// itself, except the training loop, which owns its run's line.
#include <atomic>
#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>

#include "libdata/core/progress_sink.hpp"

namespace timclr {

// "h:mm:ss" of a duration in seconds (negative as 0), for progress lines and reports.
std::string clock_text(double seconds);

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
  // Text shown after the count and rate (e.g. "epoch 3/50  loss 6.123  lr 1.2e-03").
  void set_status(const std::string& status);
  // Counts `n` as done before this run (a resumed job): they are shown but not in the rate.
  void skip(std::size_t n);
  // Prints the final "label: N unit in h:mm:ss (R unit/s)" line, once per job, to stderr.
  void finish() override;
  std::size_t count() const { return done_.load(); }
  // Forces terminal mode on or off (tests, --quiet).
  void set_interactive(bool on) { interactive_ = on; }
  // Seconds between the plain lines printed when not on a terminal (0: none until finish()).
  void set_log_interval(double seconds) { log_interval_ = seconds; }
  // The line as it would be drawn now (without the terminal's carriage return).
  std::string line();

 private:
  void draw(bool force);
  std::string line_locked(std::chrono::steady_clock::time_point now) const;
  std::string label_, unit_, status_;
  std::size_t total_ = 0, skipped_ = 0;
  std::size_t first_done_ = 0;                      // the count when the first item of this run was seen
  std::chrono::steady_clock::time_point first_at_;  // and when
  std::atomic<std::size_t> done_{0};
  std::chrono::steady_clock::time_point start_, last_draw_;
  std::mutex mutex_;
  bool interactive_;
  double log_interval_ = 30;
  bool finished_ = true;
};

}  // namespace timclr
