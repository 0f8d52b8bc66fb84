#include "libdata/shards/batch_iterator.hpp"

#include <algorithm>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <numeric>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "libdata/augment/counter_rng.hpp"
#include "libdata/augment/view_transform.hpp"
#include "libdata/core/error.hpp"

namespace timclr::shards {

std::vector<std::size_t> epoch_order(std::size_t pairs, std::uint64_t seed, std::uint64_t epoch) {
  std::vector<std::size_t> order(pairs);
  std::iota(order.begin(), order.end(), std::size_t{0});
  augment::CounterRng rng({seed, epoch, augment::kShuffleStream, augment::kShuffleStream});
  for (std::size_t i = pairs; i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
  return order;
}

std::vector<std::size_t> rank_slice(const std::vector<std::size_t>& order, int rank, int world_size, bool drop_last) {
  if (world_size < 1 || rank < 0 || rank >= world_size) {
    fail("rank " + std::to_string(rank) + " is outside world size " + std::to_string(world_size) +
         ": ranks run from 0 to world_size - 1");
  }
  const auto world = static_cast<std::size_t>(world_size);
  const std::size_t end = drop_last ? order.size() / world * world : order.size();
  std::vector<std::size_t> slice;
  slice.reserve(end / world + 1);
  for (std::size_t position = static_cast<std::size_t>(rank); position < end; position += world) {
    slice.push_back(order[position]);
  }
  return slice;
}

void augment_pair_into(const PairRecord& record, std::size_t pair, std::uint64_t epoch, const BatchConfig& config,
                       AugmentedBatch& batch, std::size_t slot) {
  const std::size_t plane = static_cast<std::size_t>(config.augment.size) * config.augment.size;
  for (std::uint64_t view = 0; view < 2; ++view) {
    const cv::Mat& rgb = record.rgb[view];
    try {
      const auto params = augment::draw_view_params(config.augment, {config.seed, epoch, pair, view}, rgb.size());
      thread_local augment::View out;  // reused: no allocation per view
      augment::apply_view_into(params, config.augment, rgb, record.depth[view], out);
      augment::normalize_rgb(out.rgb, batch.views[view].rgb.data() + slot * 3 * plane);
      augment::normalize_depth(out.depth, batch.views[view].depth.data() + slot * plane);
    } catch (const DataError& error) {
      const int frame = view == 0 ? record.meta.t1 : record.meta.t2;
      fail(Where::in_sample(record.meta.sample, frame), "pair " + std::to_string(pair) + ": " + error.what());
    }
  }
}

namespace {

// One batch being made: the caller waits on `ready`, a worker fills `batch` or `error`.
struct Slot {
  std::mutex mutex;
  std::condition_variable done;
  bool ready = false;
  AugmentedBatch batch;
  std::exception_ptr error;
};

int resolve_threads(int threads) { return threads > 0 ? threads : tbb::info::default_concurrency(); }

}  // namespace

struct AugmentedBatchIterator::State {
  State(const PairSource& source_, BatchConfig config_)
      : source(source_), config(std::move(config_)), threads(resolve_threads(config.threads)) {
    // The caller never works in the arena (it consumes batches meanwhile), so the arena needs
    // `threads` TBB workers; TBB's default pool has one fewer than the cores.
    const auto wanted = static_cast<std::size_t>(threads) + 1;
    if (tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism) < wanted) {
      parallelism = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, wanted);
    }
    arena.initialize(threads, 0);
  }

  AugmentedBatch make_batch(const std::vector<std::size_t>& slice, std::uint64_t batch_epoch, std::size_t index);
  void submit_until(std::size_t limit);
  void drain();

  const PairSource& source;
  BatchConfig config;
  int threads;
  std::unique_ptr<tbb::global_control> parallelism;
  tbb::task_arena arena;

  std::mutex flight_mutex;
  std::condition_variable flight_done;
  std::size_t in_flight = 0;
  bool cancelled = false;  // guarded by flight_mutex; read by workers before each batch

  std::mutex spare_mutex;
  std::vector<AugmentedBatch> spare;  // recycled batches whose buffers are reused

  std::uint64_t epoch = 0;
  std::shared_ptr<const std::vector<std::size_t>> slice;
  std::size_t batches = 0, next_submit = 0, next_take = 0;
  std::deque<std::shared_ptr<Slot>> pending;
};

AugmentedBatch AugmentedBatchIterator::State::make_batch(const std::vector<std::size_t>& order,
                                                         std::uint64_t batch_epoch, std::size_t index) {
  const std::size_t begin = index * config.batch_size;
  const std::size_t count = std::min(config.batch_size, order.size() - begin);
  const auto side = static_cast<std::size_t>(config.augment.size);
  AugmentedBatch batch;
  {
    std::lock_guard<std::mutex> lock(spare_mutex);
    if (!spare.empty()) {
      batch = std::move(spare.back());
      spare.pop_back();
    }
  }
  batch.epoch = batch_epoch;
  batch.index = index;
  batch.image_size = config.augment.size;
  batch.pairs.assign(order.begin() + static_cast<std::ptrdiff_t>(begin),
                     order.begin() + static_cast<std::ptrdiff_t>(begin + count));
  batch.meta.resize(count);
  for (auto& view : batch.views) {
    view.rgb.resize(count * 3 * side * side);
    view.depth.resize(count * side * side);
  }
  // OpenCV's own threading is left alone (no process-wide cv::setNumThreads): on 224 px views its
  // calls run as one stripe on the calling worker, measured no faster with setNumThreads(0).
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 1), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t slot = range.begin(); slot != range.end(); ++slot) {
      const PairRecord record = source.read(batch.pairs[slot]);
      // Keyed on the plan index when the shard has one, as `pairs build --views` draws.
      const std::size_t key =
          record.meta.plan_pair >= 0 ? static_cast<std::size_t>(record.meta.plan_pair) : batch.pairs[slot];
      augment_pair_into(record, key, batch_epoch, config, batch, slot);
      batch.meta[slot] = record.meta;
    }
  });
  return batch;
}

void AugmentedBatchIterator::State::submit_until(std::size_t limit) {
  for (; next_submit < std::min(limit, batches); ++next_submit) {
    auto slot = std::make_shared<Slot>();
    pending.push_back(slot);
    {
      std::lock_guard<std::mutex> lock(flight_mutex);
      ++in_flight;
    }
    arena.enqueue([this, slot, order = slice, batch_epoch = epoch, index = next_submit] {
      bool skip;
      {
        std::lock_guard<std::mutex> lock(flight_mutex);
        skip = cancelled;
      }
      if (!skip) {
        try {
          slot->batch = make_batch(*order, batch_epoch, index);
        } catch (...) {
          slot->error = std::current_exception();
        }
      }
      {
        std::lock_guard<std::mutex> lock(slot->mutex);
        slot->ready = true;
      }
      slot->done.notify_all();
      std::lock_guard<std::mutex> lock(flight_mutex);
      if (--in_flight == 0) flight_done.notify_all();
    });
  }
}

void AugmentedBatchIterator::State::drain() {
  std::unique_lock<std::mutex> lock(flight_mutex);
  cancelled = true;
  flight_done.wait(lock, [this] { return in_flight == 0; });
  cancelled = false;
  pending.clear();
}

AugmentedBatchIterator::AugmentedBatchIterator(const PairSource& source, BatchConfig config) {
  if (config.batch_size == 0) fail("batch size must be at least 1");
  if (config.prefetch == 0) fail("prefetch must be at least 1 batch");
  if (config.augment.size < 1) fail("view size must be at least 1 pixel");
  rank_slice({}, config.rank, config.world_size, config.drop_last);  // validates rank and world size
  state_ = std::make_unique<State>(source, std::move(config));
  start_epoch(0);
}

AugmentedBatchIterator::~AugmentedBatchIterator() { state_->drain(); }

void AugmentedBatchIterator::start_epoch(std::uint64_t epoch, std::size_t first_batch) {
  State& s = *state_;
  s.drain();
  s.epoch = epoch;
  s.slice = std::make_shared<const std::vector<std::size_t>>(rank_slice(
      epoch_order(s.source.size(), s.config.seed, epoch), s.config.rank, s.config.world_size, s.config.drop_last));
  const std::size_t b = s.config.batch_size;
  s.batches = s.config.drop_last ? s.slice->size() / b : (s.slice->size() + b - 1) / b;
  s.next_submit = s.next_take = std::min(first_batch, s.batches);
  s.submit_until(s.next_take + s.config.prefetch);
}

std::optional<AugmentedBatch> AugmentedBatchIterator::next() {
  State& s = *state_;
  if (s.next_take >= s.batches) return std::nullopt;
  s.submit_until(s.next_take + 1 + s.config.prefetch);  // this batch plus `prefetch` behind it
  const auto slot = s.pending.front();
  s.pending.pop_front();
  ++s.next_take;
  std::unique_lock<std::mutex> lock(slot->mutex);
  slot->done.wait(lock, [&] { return slot->ready; });
  if (slot->error) std::rethrow_exception(slot->error);
  return std::move(slot->batch);
}

void AugmentedBatchIterator::recycle(AugmentedBatch batch) {
  State& s = *state_;
  std::lock_guard<std::mutex> lock(s.spare_mutex);
  if (s.spare.size() < s.config.prefetch + 1) s.spare.push_back(std::move(batch));
}

std::size_t AugmentedBatchIterator::batches_per_epoch() const { return state_->batches; }

}  // namespace timclr::shards
