#pragma once
// Augmented detection batches for a trainer, beside the pair iterator (batches/pair_batch_iterator.hpp)
// and sharing its epoch shuffle (epoch_order), rank slicing (rank_slice) and buffers
// (FloatArray): each epoch a shuffled order of a DetectionSource, this rank's slice of it, cut
// into batches that TBB workers make a few batches ahead of the caller. Each image is augmented
// by augment_detection (detection_augment.hpp), a pure function of (seed, epoch, image), so a
// batch is identical for any thread count.
//
// Batch layout (float32, contiguous, nothing here knows about torch):
//   rgb    [B, 3, S, S]  RGB planes, (v / 255 - rgb_mean) / rgb_std; by default plain [0, 1]
//                        (the YOLO convention: no ImageNet normalisation)
//   depth  [B, 1, S, S]  min(mm / 10000, 1); 0 = no reading or padding; an image without depth
//                        (RGB-only datasets such as COCO) is all 0 with has_depth[b] = 0
//   boxes  [K, 6]        (batch index b, class index, cx, cy, w, h), centre and size in pixels
//                        of the S x S output; class index k is source.category_ids()[k]; rows
//                        grouped by b in batch order
//   images / image_ids / has_depth: per image, source index, dataset.json id, depth flag
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "libdata/batches/detection_augment.hpp"
#include "libdata/batches/pair_batch_iterator.hpp"
#include "libdata/shards/detection_shard_reader.hpp"

namespace timclr::batches {

// Caller-owned destination of one batch: rgb[B * 3 * S * S] and depth[B * S * S] floats.
struct DetectionDestination {
  float* rgb = nullptr;
  float* depth = nullptr;
};

struct DetectionBatchConfig {
  std::size_t batch_size = 8;  // B
  bool drop_last = false;      // drop this rank's final short batch (see batches::rank_slice)
  std::uint64_t seed = 0;      // keys the shuffle and every augmentation draw
  int rank = 0;
  int world_size = 1;
  int threads = 0;           // augmentation threads; 0 = one per core TBB sees
  std::size_t prefetch = 2;  // batches made ahead of the one the caller holds (>= 1)
  DetectionAugmentConfig augment;
  // Optional: where batch `index` of `epoch` (of `images` images) is written, e.g. into pinned
  // tensors of a ring the caller keeps. Called on a worker thread; the memory must stay valid
  // and untouched until the caller has taken and used that batch. Unset: the batch owns its
  // buffers (reused through recycle()).
  std::function<DetectionDestination(std::uint64_t epoch, std::size_t index, std::size_t images)> destination;
};

struct DetectionBatch {
  DetectionBatch() = default;
  DetectionBatch(DetectionBatch&&) = default;
  DetectionBatch& operator=(DetectionBatch&&) = default;
  DetectionBatch(const DetectionBatch&) = delete;  // rgb / depth may point into the storage
  DetectionBatch& operator=(const DetectionBatch&) = delete;

  std::uint64_t epoch = 0;
  std::size_t index = 0;                // batch number within the epoch on this rank
  int image_size = 0;                   // S
  std::vector<std::size_t> images;      // DetectionSource indices, batch order
  std::vector<int> image_ids;           // dataset.json ids (a mosaic: of its first tile)
  std::vector<std::uint8_t> has_depth;  // 1 when the image had a depth plane
  float* rgb = nullptr;                 // [B, 3, S, S]: the storage below or the caller's
  float* depth = nullptr;               // [B, 1, S, S]
  std::vector<float> boxes;             // [K, 6]
  FloatArray rgb_storage, depth_storage;

  std::size_t size() const { return images.size(); }
  std::size_t box_count() const { return boxes.size() / 6; }
};

class DetectionBatchIterator {
 public:
  // `source` must outlive the iterator. DataError on batch_size 0, prefetch 0, size < 1, a bad
  // rank, or a negative or out-of-range augmentation parameter. Starts epoch 0.
  DetectionBatchIterator(const shards::DetectionSource& source, DetectionBatchConfig config);
  ~DetectionBatchIterator();
  DetectionBatchIterator(const DetectionBatchIterator&) = delete;
  DetectionBatchIterator& operator=(const DetectionBatchIterator&) = delete;

  // Restarts at batch `first_batch` of `epoch` (a resumed run skips the batches it has trained
  // on without making them), dropping batches prefetched for the previous one.
  void start_epoch(std::uint64_t epoch, std::size_t first_batch = 0);
  // The next batch of the current epoch, or nullopt after its last. Rethrows a DataError raised
  // while making it (naming the shard file and image).
  std::optional<DetectionBatch> next();
  // Hands a consumed batch back so later batches reuse its buffers. Optional.
  void recycle(DetectionBatch batch);
  std::size_t batches_per_epoch() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace timclr::batches
