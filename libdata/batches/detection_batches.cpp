#include "libdata/batches/detection_batches.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <mutex>
#include <string>

#include "libdata/augment/view_transform.hpp"
#include "libdata/batches/batch_prefetcher.hpp"
#include "libdata/core/error.hpp"

namespace timclr::batches {
namespace {

void check_config(const DetectionBatchConfig& c) {
  if (c.batch_size == 0) fail("batch size must be at least 1");
  if (c.prefetch == 0) fail("prefetch must be at least 1 batch");
  const DetectionAugmentConfig& a = c.augment;
  if (a.size < 1) fail("detection image size must be at least 1 pixel");
  auto in = [](double v, double lo, double hi, const char* name) {
    if (!(v >= lo && v <= hi))
      fail(std::string("detection augmentation: ") + name + " = " + std::to_string(v) + " is outside [" +
           std::to_string(lo) + ", " + std::to_string(hi) + "]");
  };
  in(a.flip, 0, 1, "flip");
  in(a.scale, 0, 0.99, "scale");
  in(a.translate, 0, 1, "translate");
  in(a.hsv_h, 0, 1, "hsv_h");
  in(a.hsv_s, 0, 1, "hsv_s");
  in(a.hsv_v, 0, 1, "hsv_v");
  in(a.mosaic, 0, 1, "mosaic");
  in(a.min_box_side, 0, a.size, "min_box_side");
  in(a.min_box_visible, 0, 1, "min_box_visible");
  for (float s : a.rgb_std) in(s, 1e-6, 1e6, "rgb_std");
  batches::rank_slice({}, c.rank, c.world_size, c.drop_last);  // validates rank and world size
}

}  // namespace

struct DetectionBatchIterator::State {
  State(const shards::DetectionSource& source_, DetectionBatchConfig config_)
      : source(source_),
        config(std::move(config_)),
        prefetcher(config.threads, config.prefetch,
                   [this](std::uint64_t epoch, std::size_t index, DetectionBatch reuse) {
                     return make_batch(epoch, index, std::move(reuse));
                   }) {}

  DetectionBatch make_batch(std::uint64_t batch_epoch, std::size_t index, DetectionBatch batch);

  const shards::DetectionSource& source;
  DetectionBatchConfig config;
  std::shared_ptr<const std::vector<std::size_t>> slice;  // replaced only between drained epochs
  std::size_t batches = 0;
  BatchPrefetcher<DetectionBatch> prefetcher;  // last: its destructor waits for the workers
};

DetectionBatch DetectionBatchIterator::State::make_batch(std::uint64_t batch_epoch, std::size_t index,
                                                         DetectionBatch batch) {
  const std::vector<std::size_t>& order = *slice;
  const std::size_t begin = index * config.batch_size;
  const std::size_t count = std::min(config.batch_size, order.size() - begin);
  const auto side = static_cast<std::size_t>(config.augment.size), plane = side * side;
  batch.epoch = batch_epoch;
  batch.index = index;
  batch.image_size = config.augment.size;
  batch.images.assign(order.begin() + static_cast<std::ptrdiff_t>(begin),
                      order.begin() + static_cast<std::ptrdiff_t>(begin + count));
  batch.image_ids.assign(count, 0);
  batch.has_depth.assign(count, 0);
  if (config.destination) {
    const DetectionDestination d = config.destination(batch_epoch, index, count);
    if (d.rgb == nullptr || d.depth == nullptr) fail("detection batches: the destination gave a null buffer");
    batch.rgb = d.rgb;
    batch.depth = d.depth;
  } else {
    batch.rgb_storage.resize(count * 3 * plane);
    batch.depth_storage.resize(count * plane);
    batch.rgb = batch.rgb_storage.data();
    batch.depth = batch.depth_storage.data();
  }
  std::vector<std::vector<float>> rows(count);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 1), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t slot = range.begin(); slot != range.end(); ++slot) {
      thread_local AugmentedDetection a;  // reused: no S x S allocation per image
      augment_detection_into(source, batch.images[slot], config.seed, batch_epoch, config.augment, a);
      normalize_detection_rgb(a.rgb, config.augment, batch.rgb + slot * 3 * plane);
      augment::normalize_depth(a.depth, batch.depth + slot * plane);
      batch.image_ids[slot] = a.image_id;
      batch.has_depth[slot] = a.has_depth ? 1 : 0;
      for (std::size_t b = 0; b < a.boxes.size(); ++b) {
        const auto& x = a.boxes[b];
        rows[slot].insert(rows[slot].end(), {static_cast<float>(slot), static_cast<float>(a.classes[b]),
                                             x[0] + x[2] / 2, x[1] + x[3] / 2, x[2], x[3]});
      }
    }
  });
  batch.boxes.clear();
  for (const auto& r : rows) batch.boxes.insert(batch.boxes.end(), r.begin(), r.end());
  return batch;
}

DetectionBatchIterator::DetectionBatchIterator(const shards::DetectionSource& source, DetectionBatchConfig config) {
  check_config(config);
  state_ = std::make_unique<State>(source, std::move(config));
  start_epoch(0);
}

DetectionBatchIterator::~DetectionBatchIterator() = default;

void DetectionBatchIterator::start_epoch(std::uint64_t epoch, std::size_t first_batch) {
  State& s = *state_;
  s.prefetcher.restart(epoch, 0);  // drains the batches of the previous epoch first
  s.slice = std::make_shared<const std::vector<std::size_t>>(
      batches::rank_slice(batches::epoch_order(s.source.size(), s.config.seed, epoch), s.config.rank,
                          s.config.world_size, s.config.drop_last));
  const std::size_t b = s.config.batch_size;
  s.batches = s.config.drop_last ? s.slice->size() / b : (s.slice->size() + b - 1) / b;
  s.prefetcher.restart(epoch, s.batches, first_batch);
}

std::optional<DetectionBatch> DetectionBatchIterator::next() { return state_->prefetcher.next(); }

void DetectionBatchIterator::recycle(DetectionBatch batch) {
  if (batch.rgb != batch.rgb_storage.data()) return;  // the caller's memory: nothing to reuse
  state_->prefetcher.recycle(std::move(batch));
}

std::size_t DetectionBatchIterator::batches_per_epoch() const { return state_->batches; }

}  // namespace timclr::batches
