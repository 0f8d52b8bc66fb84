#pragma once
// The prefetch machinery of a batch iterator, independent of what a batch holds: batch k of an
// epoch is made by make(epoch, k) on a TBB task_arena of `threads` workers, at most `prefetch`
// batches ahead of the one the caller takes; restarting an epoch cancels the batches not begun
// and waits for those running. Errors raised by make() are rethrown by next(). Batches the caller
// hands back (recycle) are kept, at most prefetch + 1, and passed to make() for reuse, so later
// batches fill buffers that are already allocated and touched.
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include <tbb/info.h>
#include <tbb/task_arena.h>

namespace timclr::batches {

template <class Batch>
class BatchPrefetcher {
 public:
  // `reuse` is a recycled batch whose buffers make() may fill again, or a default Batch.
  using Make = std::function<Batch(std::uint64_t epoch, std::size_t index, Batch reuse)>;

  // threads 0 = one per core TBB sees. make() may itself run tbb::parallel_for: it runs inside
  // the arena, so its inner loops use the same workers. The arena bounds this iterator alone;
  // process-wide TBB settings are left to the application. The caller never works in the arena
  // (it consumes batches meanwhile), so the arena's `threads` slots are filled from TBB's worker
  // pool, which has one thread fewer than the cores unless the application widens it.
  BatchPrefetcher(int threads, std::size_t prefetch, Make make)
      : threads_(threads > 0 ? threads : tbb::info::default_concurrency()),
        prefetch_(prefetch),
        make_(std::move(make)),
        arena_(threads_, 0) {}
  ~BatchPrefetcher() { drain(); }
  BatchPrefetcher(const BatchPrefetcher&) = delete;
  BatchPrefetcher& operator=(const BatchPrefetcher&) = delete;

  int threads() const { return threads_; }

  // Drops what was prefetched and starts the `batches` batches of `epoch` at batch `first`
  // (a resumed trainer's position; the batches before it are never made).
  void restart(std::uint64_t epoch, std::size_t batches, std::size_t first = 0) {
    drain();
    epoch_ = epoch;
    batches_ = batches;
    next_submit_ = next_take_ = std::min(first, batches);
    submit_until(next_take_ + prefetch_);
  }

  // Keeps a consumed batch for make() to reuse. Thread-safe; beyond prefetch + 1 spares (as many
  // as can be in flight) the batch is freed.
  void recycle(Batch batch) {
    std::lock_guard<std::mutex> lock(spare_mutex_);
    if (spare_.size() < prefetch_ + 1) spare_.push_back(std::move(batch));
  }

  std::optional<Batch> next() {
    if (next_take_ >= batches_) return std::nullopt;
    submit_until(next_take_ + 1 + prefetch_);  // this batch plus `prefetch` behind it
    const auto slot = pending_.front();
    pending_.pop_front();
    ++next_take_;
    std::unique_lock<std::mutex> lock(slot->mutex);
    slot->done.wait(lock, [&] { return slot->ready; });
    if (slot->error) std::rethrow_exception(slot->error);
    return std::move(slot->batch);
  }

 private:
  struct Slot {
    std::mutex mutex;
    std::condition_variable done;
    bool ready = false;
    Batch batch;
    std::exception_ptr error;
  };

  void submit_until(std::size_t limit) {
    for (; next_submit_ < std::min(limit, batches_); ++next_submit_) {
      auto slot = std::make_shared<Slot>();
      pending_.push_back(slot);
      {
        std::lock_guard<std::mutex> lock(flight_mutex_);
        ++in_flight_;
      }
      arena_.enqueue([this, slot, epoch = epoch_, index = next_submit_] {
        bool skip;
        {
          std::lock_guard<std::mutex> lock(flight_mutex_);
          skip = cancelled_;
        }
        if (!skip) {
          try {
            slot->batch = make_(epoch, index, take_spare());
          } catch (...) {
            slot->error = std::current_exception();
          }
        }
        {
          std::lock_guard<std::mutex> lock(slot->mutex);
          slot->ready = true;
        }
        slot->done.notify_all();
        std::lock_guard<std::mutex> lock(flight_mutex_);
        if (--in_flight_ == 0) flight_done_.notify_all();
      });
    }
  }

  Batch take_spare() {
    std::lock_guard<std::mutex> lock(spare_mutex_);
    if (spare_.empty()) return Batch();
    Batch batch = std::move(spare_.back());
    spare_.pop_back();
    return batch;
  }

  void drain() {
    std::unique_lock<std::mutex> lock(flight_mutex_);
    cancelled_ = true;
    flight_done_.wait(lock, [this] { return in_flight_ == 0; });
    cancelled_ = false;
    pending_.clear();
  }

  int threads_;
  std::size_t prefetch_;
  Make make_;
  std::mutex spare_mutex_;
  std::vector<Batch> spare_;
  tbb::task_arena arena_;
  std::mutex flight_mutex_;
  std::condition_variable flight_done_;
  std::size_t in_flight_ = 0;
  bool cancelled_ = false;
  std::uint64_t epoch_ = 0;
  std::size_t batches_ = 0, next_submit_ = 0, next_take_ = 0;
  std::deque<std::shared_ptr<Slot>> pending_;
};

}  // namespace timclr::batches
