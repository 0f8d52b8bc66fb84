#pragma once
// The part of a TrainTask that only moves batches: an iterator of libdata's batches (pair or
// detection), started at (epoch, first batch), the batch in hand, and its buffers handed back
// after the step. A task derives from it and writes model() and loss() over `batch()`.
#include <cstdint>
#include <optional>
#include <utility>

#include "liblearn/train/runner.hpp"

namespace timclr::learn {

template <typename Iterator>
class IteratorTask : public TrainTask {
 public:
  using Batch = typename decltype(std::declval<Iterator&>().next())::value_type;

  template <typename... Args>
  explicit IteratorTask(Args&&... args) : iterator_(std::forward<Args>(args)...) {}

  std::int64_t batches_per_epoch() const override { return static_cast<std::int64_t>(iterator_.batches_per_epoch()); }
  void start_epoch(std::int64_t epoch, std::int64_t first) override {
    iterator_.start_epoch(static_cast<std::uint64_t>(epoch), static_cast<std::size_t>(first));
  }
  bool fetch() override {
    batch_ = iterator_.next();
    return batch_.has_value();
  }
  std::int64_t batch_samples() const override { return static_cast<std::int64_t>(batch_->size()); }
  void release() override {
    iterator_.recycle(std::move(*batch_));
    batch_.reset();
  }

 protected:
  Batch& batch() { return *batch_; }

 private:
  Iterator iterator_;
  std::optional<Batch> batch_;
};

}  // namespace timclr::learn
