#pragma once
// How a long job reports progress: through a ProgressSink its caller hands it, never by printing
// itself. No sink (nullptr) means silence; the terminal line (Progress, progress.hpp) is one sink,
// a training runner's log or a test's recorder another.
#include <cstddef>
#include <string>

namespace timclr {

class ProgressSink {
 public:
  virtual ~ProgressSink() = default;
  // A job starts: `total` units of `unit` ("pairs", "samples") to do, 0 when not known.
  virtual void begin(const std::string& label, std::size_t total, const std::string& unit) = 0;
  // `n` more units are done. May be called from several threads at once.
  virtual void advance(std::size_t n) = 0;
  // The job has ended (after its last advance). A job that throws does not call it.
  virtual void finish() = 0;
};

// One job's reporting to an optional sink: begin() on construction, advance() from any thread,
// finish() once. With a null sink every call does nothing.
class ProgressReport {
 public:
  ProgressReport(ProgressSink* sink, const std::string& label, std::size_t total, const std::string& unit)
      : sink_(sink) {
    if (sink_) sink_->begin(label, total, unit);
  }
  void advance(std::size_t n = 1) {
    if (sink_) sink_->advance(n);
  }
  void finish() {
    if (sink_ && !finished_) sink_->finish();
    finished_ = true;
  }

 private:
  ProgressSink* sink_;
  bool finished_ = false;
};

}  // namespace timclr
