#include "libdata/batches/pair_batch_iterator.hpp"

#include <algorithm>
#include <mutex>
#include <numeric>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "libdata/augment/counter_rng.hpp"
#include "libdata/augment/view_transform.hpp"
#include "libdata/batches/batch_prefetcher.hpp"
#include "libdata/core/error.hpp"

namespace timclr::batches {

std::vector<std::size_t> epoch_order(std::size_t pairs, std::uint64_t seed, std::uint64_t epoch) {
  std::vector<std::size_t> order(pairs);
  std::iota(order.begin(), order.end(), std::size_t{0});
  augment::CounterRng rng({seed, epoch, augment::kShuffleStream, augment::kShuffleStream});
  for (std::size_t i = pairs; i > 1; --i) std::swap(order[i - 1], order[rng.scaled(i)]);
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

void augment_pair_into(const shards::PairRecord& record, std::size_t pair, std::uint64_t epoch,
                       const BatchConfig& config, AugmentedBatch& batch, std::size_t slot) {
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

struct AugmentedBatchIterator::State {
  State(const shards::PairSource& source_, BatchConfig config_)
      : source(source_),
        config(config_),
        prefetcher(config.threads, config.prefetch,
                   [this](std::uint64_t epoch, std::size_t index, AugmentedBatch reuse) {
                     return make_batch(*slice, epoch, index, std::move(reuse));
                   }) {}

  AugmentedBatch make_batch(const std::vector<std::size_t>& slice, std::uint64_t batch_epoch, std::size_t index,
                            AugmentedBatch batch);

  const shards::PairSource& source;
  BatchConfig config;

  std::shared_ptr<const std::vector<std::size_t>> slice;  // replaced only while nothing is in flight
  std::size_t batches = 0;
  batches::BatchPrefetcher<AugmentedBatch> prefetcher;  // last: its destructor waits for the workers
};

AugmentedBatch AugmentedBatchIterator::State::make_batch(const std::vector<std::size_t>& order,
                                                         std::uint64_t batch_epoch, std::size_t index,
                                                         AugmentedBatch batch) {
  const std::size_t begin = index * config.batch_size;
  const std::size_t count = std::min(config.batch_size, order.size() - begin);
  const auto side = static_cast<std::size_t>(config.augment.size);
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
      const shards::PairRecord record = source.read(batch.pairs[slot]);
      // Keyed on the plan index when the shard has one, as `pairs build --views` draws.
      const std::size_t key =
          record.meta.plan_pair >= 0 ? static_cast<std::size_t>(record.meta.plan_pair) : batch.pairs[slot];
      augment_pair_into(record, key, batch_epoch, config, batch, slot);
      batch.meta[slot] = record.meta;
    }
  });
  return batch;
}

AugmentedBatchIterator::AugmentedBatchIterator(const shards::PairSource& source, BatchConfig config) {
  if (config.batch_size == 0) fail("batch size must be at least 1");
  if (config.prefetch == 0) fail("prefetch must be at least 1 batch");
  if (config.augment.size < 1) fail("view size must be at least 1 pixel");
  rank_slice({}, config.rank, config.world_size, config.drop_last);  // validates rank and world size
  state_ = std::make_unique<State>(source, config);
  start_epoch(0);
}

AugmentedBatchIterator::~AugmentedBatchIterator() = default;

void AugmentedBatchIterator::start_epoch(std::uint64_t epoch, std::size_t first_batch) {
  State& s = *state_;
  s.prefetcher.restart(epoch, 0);  // waits for the batches of the previous epoch
  s.slice = std::make_shared<const std::vector<std::size_t>>(rank_slice(
      epoch_order(s.source.size(), s.config.seed, epoch), s.config.rank, s.config.world_size, s.config.drop_last));
  const std::size_t b = s.config.batch_size;
  s.batches = s.config.drop_last ? s.slice->size() / b : (s.slice->size() + b - 1) / b;
  s.prefetcher.restart(epoch, s.batches, first_batch);
}

std::optional<AugmentedBatch> AugmentedBatchIterator::next() { return state_->prefetcher.next(); }

void AugmentedBatchIterator::recycle(AugmentedBatch batch) { state_->prefetcher.recycle(std::move(batch)); }

std::size_t AugmentedBatchIterator::batches_per_epoch() const { return state_->batches; }

}  // namespace timclr::batches
