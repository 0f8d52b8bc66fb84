#pragma once
// Augmented batches for a trainer: each epoch a shuffled order of a PairSource (a pure function of
// seed and epoch), this rank's slice of it, cut into batches of two MoCo v3 views per pair, made
// by TBB workers a few batches ahead of the caller. The buffers are plain float arrays in NCHW
// order so liblearn can wrap them with torch::from_blob; nothing here knows about torch.
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "libdata/augment/view_params.hpp"
#include "libdata/shards/pair_record.hpp"

namespace timclr::batches {

struct BatchConfig {
  std::size_t batch_size = 256;  // B
  bool drop_last = true;         // drop this rank's final short batch (and equalise ranks, see rank_slice)
  std::uint64_t seed = 0;        // keys the shuffle and every augmentation draw
  int rank = 0;                  // distributed training: this process's slice of each epoch
  int world_size = 1;
  int threads = 0;           // augmentation threads; 0 = one per core TBB sees
  std::size_t prefetch = 2;  // batches made ahead of the one the caller holds (>= 1); each
                             // costs 2 * B * 4 * S * S floats (411 MB at B 256, S 224)
  augment::AugmentConfig augment;
};

// std::allocator that leaves floats uninitialised on resize: the workers write every element,
// so zero-filling a 400 MB batch first (serially) would only cost time.
template <class T>
struct UninitializedAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = UninitializedAllocator<U>;
  };
  UninitializedAllocator() = default;
  template <class U>
  UninitializedAllocator(const UninitializedAllocator<U>&) noexcept {}  // NOLINT: allocator rebinding
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};
using FloatArray = std::vector<float, UninitializedAllocator<float>>;

// One view of every pair of a batch: rgb [B,3,S,S] (ImageNet-normalised), depth [B,1,S,S]
// (millimetres / augment::kDepthScaleMm, clipped to [0, 1]), float32, contiguous.
struct ViewTensors {
  FloatArray rgb;
  FloatArray depth;
};

struct AugmentedBatch {
  std::uint64_t epoch = 0;
  std::size_t index = 0;               // batch number within the epoch on this rank
  int image_size = 0;                  // S
  std::vector<std::size_t> pairs;      // shards::PairSource indices, batch order
  std::vector<shards::PairMeta> meta;  // the same order
  std::array<ViewTensors, 2> views;    // view 1 (from frame t1) and view 2 (from frame t2)
  std::size_t size() const { return pairs.size(); }
};

// The shuffled order of [0, pairs) for `epoch`: a Fisher-Yates shuffle driven by the counter
// stream (seed, epoch, kShuffleStream), identical on every machine.
std::vector<std::size_t> epoch_order(std::size_t pairs, std::uint64_t seed, std::uint64_t epoch);

// Rank `rank` of `world_size` takes positions rank, rank + world_size, ... of `order` (the
// DistributedSampler layout): the ranks are disjoint and, without drop_last, cover the order. With
// drop_last every rank takes exactly floor(size / world_size) positions, so all ranks run the same
// number of steps (a collective would hang otherwise). DataError on rank outside [0, world_size).
std::vector<std::size_t> rank_slice(const std::vector<std::size_t>& order, int rank, int world_size, bool drop_last);

// The two augmented views of pair `pair` (already read) in `epoch`, written into slot `slot` of
// `batch` (whose buffers must hold at least slot + 1 pairs). Deterministic in its arguments.
// A DataError from a bad frame names the pair's sample and frame.
void augment_pair_into(const shards::PairRecord& record, std::size_t pair, std::uint64_t epoch,
                       const BatchConfig& config, AugmentedBatch& batch, std::size_t slot);

class AugmentedBatchIterator {
 public:
  // `source` must outlive the iterator. DataError on batch_size 0, prefetch 0, a bad rank, or a
  // mode the augmentation rejects. Starts epoch 0.
  AugmentedBatchIterator(const shards::PairSource& source, BatchConfig config);
  ~AugmentedBatchIterator();  // waits for the batches in flight
  AugmentedBatchIterator(const AugmentedBatchIterator&) = delete;
  AugmentedBatchIterator& operator=(const AugmentedBatchIterator&) = delete;

  // Restarts at batch `first_batch` of `epoch` (0 = its first; a resumed trainer passes the batch
  // it stopped at), dropping batches prefetched before. Batches before `first_batch` are not made.
  void start_epoch(std::uint64_t epoch, std::size_t first_batch = 0);
  // The next batch of the current epoch, or nullopt after its last. Rethrows a DataError raised
  // while making the batch (a pair that fails to read or to augment).
  std::optional<AugmentedBatch> next();
  // Hands a consumed batch back so the next batches reuse its buffers instead of fresh memory,
  // whose first-touch page faults cost about as much as the augmentation. Optional; the iterator
  // keeps at most prefetch + 1 spare batches.
  void recycle(AugmentedBatch batch);
  // Batches this rank gets per epoch (the same every epoch).
  std::size_t batches_per_epoch() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace timclr::batches
