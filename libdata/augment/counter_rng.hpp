#pragma once
// A counter-based random stream: draw number n of stream (seed, epoch, pair, view) is a pure
// hash of those five integers, so any view (or any epoch's shuffle) is regenerated bit for bit
// on any thread, in any order, without carrying generator state between pairs.
// Every mixing step is core/random.hpp's mix64 (one SplitMix64 step).
#include <cstdint>

#include "libdata/core/random.hpp"

namespace timclr::augment {

// The identity of one random stream. `view` is 0 or 1 for the two views of a pair; other users
// (the per-epoch shuffle) pick a `pair`/`view` value no view can have (see kShuffleStream).
struct StreamKey {
  std::uint64_t seed = 0;
  std::uint64_t epoch = 0;
  std::uint64_t pair = 0;
  std::uint64_t view = 0;
};

inline constexpr std::uint64_t kShuffleStream = ~std::uint64_t{0};

class CounterRng : public Draws<CounterRng> {
 public:
  // Chains the four key words through the mixer, so (1, 2) and (2, 1) are unrelated streams.
  explicit CounterRng(const StreamKey& key)
      : base_(mix64(mix64(mix64(mix64(key.seed) ^ key.epoch) ^ key.pair) ^ key.view)) {}

  // Draw number `counter_` of this stream; two mixing rounds decorrelate neighbouring counters.
  // The views draw integers by the scaled rule (Draws::scaled).
  std::uint64_t next() { return mix64(base_ ^ mix64(counter_++)); }

 private:
  std::uint64_t base_;
  std::uint64_t counter_ = 0;
};

}  // namespace timclr::augment
