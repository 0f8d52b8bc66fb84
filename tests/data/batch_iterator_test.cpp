// The augmented-batch iterator over an in-memory PairSource: batches are a pure function of
// (seed, epoch) whatever the thread count, ranks take disjoint slices that cover the epoch, and
// the buffers hold exactly what augmenting each pair alone gives.
#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <numeric>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "libdata/augment/view_transform.hpp"
#include "libdata/batches/batch_prefetcher.hpp"
#include "libdata/batches/pair_batch_iterator.hpp"
#include "libdata/core/error.hpp"

namespace timclr::batches {
namespace {

using namespace timclr::shards;  // the storage these batches read

// Pairs of small noisy frames; frame t1 and t2 differ, pair i's content depends on i.
class MemoryPairs : public PairSource {
 public:
  explicit MemoryPairs(std::size_t count, std::size_t broken = ~std::size_t{0}) : broken_(broken) {
    cv::RNG rng(42);
    for (std::size_t i = 0; i < count; ++i) {
      PairRecord record;
      for (int t = 0; t < 2; ++t) {
        record.rgb[t] = cv::Mat(48, 80, CV_8UC3);
        record.depth[t] = cv::Mat(48, 80, CV_16UC1);
        rng.fill(record.rgb[t], cv::RNG::UNIFORM, 0, 256);
        rng.fill(record.depth[t], cv::RNG::UNIFORM, 0, 9000);
      }
      record.meta.sample =
          "S001C001P001R001A" + std::string(3 - std::to_string(i % 1000).size(), '0') + std::to_string(i % 1000);
      record.meta.t1 = static_cast<int>(i);
      record.meta.t2 = static_cast<int>(i) + 50;
      pairs_.push_back(record);
    }
  }
  std::size_t size() const override { return pairs_.size(); }
  PairRecord read(std::size_t i) const override {
    if (i == broken_) fail(Where("pairs.h5"), "pair " + std::to_string(i) + " is unreadable");
    return pairs_.at(i);
  }

 private:
  std::vector<PairRecord> pairs_;
  std::size_t broken_;
};

BatchConfig small_config(int threads) {
  BatchConfig config;
  config.batch_size = 8;
  config.seed = 1234;
  config.threads = threads;
  config.augment.size = 32;
  return config;
}

std::vector<AugmentedBatch> whole_epoch(AugmentedBatchIterator& batches) {
  std::vector<AugmentedBatch> out;
  while (auto batch = batches.next()) out.push_back(std::move(*batch));
  return out;
}

bool same_floats(const FloatArray& a, const FloatArray& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

void expect_same_batches(const std::vector<AugmentedBatch>& a, const std::vector<AugmentedBatch>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].pairs, b[k].pairs) << "batch " << k;
    for (int v = 0; v < 2; ++v) {
      EXPECT_TRUE(same_floats(a[k].views[v].rgb, b[k].views[v].rgb)) << "batch " << k << " view " << v;
      EXPECT_TRUE(same_floats(a[k].views[v].depth, b[k].views[v].depth)) << "batch " << k << " view " << v;
    }
  }
}

TEST(EpochOrder, IsAPermutationFixedBySeedAndEpoch) {
  const auto order = epoch_order(1000, 5, 2);
  std::vector<std::size_t> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  std::vector<std::size_t> identity(1000);
  std::iota(identity.begin(), identity.end(), std::size_t{0});
  EXPECT_EQ(sorted, identity);
  EXPECT_NE(order, identity);
  EXPECT_EQ(order, epoch_order(1000, 5, 2));
  EXPECT_NE(order, epoch_order(1000, 5, 3));
  EXPECT_NE(order, epoch_order(1000, 6, 2));
}

TEST(RankSlice, RanksAreDisjointAndCoverTheEpoch) {
  const auto order = epoch_order(103, 1, 0);
  std::multiset<std::size_t> seen;
  for (int rank = 0; rank < 4; ++rank) {
    for (const auto pair : rank_slice(order, rank, 4, false)) seen.insert(pair);
  }
  EXPECT_EQ(seen, std::multiset<std::size_t>(order.begin(), order.end()));
}

TEST(RankSlice, DropLastGivesEveryRankTheSameCount) {
  const auto order = epoch_order(103, 1, 0);
  std::set<std::size_t> seen;
  for (int rank = 0; rank < 4; ++rank) {
    const auto slice = rank_slice(order, rank, 4, true);
    EXPECT_EQ(slice.size(), 25u);
    seen.insert(slice.begin(), slice.end());
  }
  EXPECT_EQ(seen.size(), 100u);  // still disjoint
}

TEST(RankSlice, RankOutsideTheWorldIsAClearError) {
  EXPECT_THROW(rank_slice({1, 2, 3}, 2, 2, false), DataError);
  EXPECT_THROW(rank_slice({1, 2, 3}, -1, 2, false), DataError);
}

TEST(AugmentedBatchIterator, SameBatchesForAnyThreadCount) {
  const MemoryPairs source(37);
  AugmentedBatchIterator one(source, small_config(1));
  AugmentedBatchIterator three(source, small_config(3));
  const auto reference = whole_epoch(one);
  expect_same_batches(reference, whole_epoch(three));
  one.start_epoch(4);
  three.start_epoch(4);
  expect_same_batches(whole_epoch(one), whole_epoch(three));
}

TEST(AugmentedBatchIterator, BatchesFollowTheEpochOrderAndDropTheShortOne) {
  const MemoryPairs source(37);
  AugmentedBatchIterator batches(source, small_config(2));
  EXPECT_EQ(batches.batches_per_epoch(), 4u);
  const auto epoch = whole_epoch(batches);
  ASSERT_EQ(epoch.size(), 4u);
  const auto order = epoch_order(37, 1234, 0);
  for (std::size_t k = 0; k < epoch.size(); ++k) {
    EXPECT_EQ(epoch[k].index, k);
    EXPECT_EQ(epoch[k].pairs, std::vector<std::size_t>(order.begin() + 8 * k, order.begin() + 8 * (k + 1)));
    EXPECT_EQ(epoch[k].views[0].rgb.size(), 8u * 3 * 32 * 32);
    EXPECT_EQ(epoch[k].views[1].depth.size(), 8u * 32 * 32);
  }
  EXPECT_FALSE(batches.next().has_value());
}

TEST(AugmentedBatchIterator, KeepsTheShortLastBatchWithoutDropLast) {
  const MemoryPairs source(37);
  auto config = small_config(2);
  config.drop_last = false;
  AugmentedBatchIterator batches(source, config);
  const auto epoch = whole_epoch(batches);
  ASSERT_EQ(epoch.size(), 5u);
  EXPECT_EQ(epoch.back().size(), 5u);
  EXPECT_EQ(epoch.back().views[0].rgb.size(), 5u * 3 * 32 * 32);
}

TEST(AugmentedBatchIterator, BatchHoldsEachPairsOwnViewsAndMeta) {
  const MemoryPairs source(20);
  const auto config = small_config(2);
  AugmentedBatchIterator batches(source, config);
  const auto batch = *batches.next();
  AugmentedBatch alone;
  for (auto& view : alone.views) {
    view.rgb.resize(3 * 32 * 32);
    view.depth.resize(32 * 32);
  }
  for (std::size_t slot = 0; slot < batch.size(); ++slot) {
    const std::size_t pair = batch.pairs[slot];
    augment_pair_into(source.read(pair), pair, 0, config, alone, 0);
    for (int v = 0; v < 2; ++v) {
      EXPECT_EQ(0, std::memcmp(alone.views[v].rgb.data(), batch.views[v].rgb.data() + slot * 3 * 32 * 32,
                               3 * 32 * 32 * sizeof(float)))
          << "slot " << slot << " view " << v;
      EXPECT_EQ(0, std::memcmp(alone.views[v].depth.data(), batch.views[v].depth.data() + slot * 32 * 32,
                               32 * 32 * sizeof(float)));
    }
    EXPECT_EQ(batch.meta[slot].t1, static_cast<int>(pair));
  }
}

TEST(AugmentedBatchIterator, ViewOneComesFromFrameOneAndViewTwoFromFrameTwo) {
  MemoryPairs source(1);
  auto config = small_config(1);
  config.batch_size = 1;
  config.augment = augment::AugmentConfig::for_mode("natural-only");
  config.augment.size = 32;
  // Natural-only views are plain resizes of the centre, so a constant frame stays constant.
  struct TwoFrames : PairSource {
    std::size_t size() const override { return 1; }
    PairRecord read(std::size_t) const override {
      PairRecord record;
      record.rgb[0] = cv::Mat(48, 80, CV_8UC3, cv::Scalar(0, 0, 0));
      record.rgb[1] = cv::Mat(48, 80, CV_8UC3, cv::Scalar(255, 255, 255));
      record.depth[0] = cv::Mat(48, 80, CV_16UC1, cv::Scalar(1000));
      record.depth[1] = cv::Mat(48, 80, CV_16UC1, cv::Scalar(2000));
      return record;
    }
  } frames;
  AugmentedBatchIterator batches(frames, config);
  const auto batch = *batches.next();
  EXPECT_NEAR(batch.views[0].rgb[0], -0.485f / 0.229f, 1e-5);
  EXPECT_NEAR(batch.views[1].rgb[0], (1.0f - 0.485f) / 0.229f, 1e-5);
  EXPECT_NEAR(batch.views[0].depth[100], 0.1f, 1e-6);
  EXPECT_NEAR(batch.views[1].depth[100], 0.2f, 1e-6);
}

TEST(AugmentedBatchIterator, RanksTogetherSeeEveryPairOnce) {
  const MemoryPairs source(37);
  std::multiset<std::size_t> seen;
  for (int rank = 0; rank < 3; ++rank) {
    auto config = small_config(1);
    config.drop_last = false;
    config.rank = rank;
    config.world_size = 3;
    AugmentedBatchIterator batches(source, config);
    for (const auto& batch : whole_epoch(batches)) seen.insert(batch.pairs.begin(), batch.pairs.end());
  }
  std::multiset<std::size_t> all;
  for (std::size_t i = 0; i < 37; ++i) all.insert(i);
  EXPECT_EQ(seen, all);
}

TEST(AugmentedBatchIterator, EpochsShuffleDifferentlyAndRepeatExactly) {
  const MemoryPairs source(37);
  AugmentedBatchIterator batches(source, small_config(2));
  const auto epoch0 = whole_epoch(batches);
  batches.start_epoch(1);
  const auto epoch1 = whole_epoch(batches);
  EXPECT_NE(epoch0.front().pairs, epoch1.front().pairs);
  batches.start_epoch(0);
  expect_same_batches(epoch0, whole_epoch(batches));
}

TEST(AugmentedBatchIterator, RestartingMidEpochDropsThePrefetchedBatches) {
  const MemoryPairs source(64);
  AugmentedBatchIterator batches(source, small_config(2));
  batches.next();
  batches.start_epoch(0);
  const auto again = batches.next();
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->index, 0u);
}

TEST(AugmentedBatchIterator, UnreadablePairSurfacesAsDataError) {
  const MemoryPairs source(16, epoch_order(16, 1234, 0)[3]);  // in the first batch
  AugmentedBatchIterator batches(source, small_config(2));
  try {
    batches.next();
    FAIL() << "no error";
  } catch (const DataError& error) {
    EXPECT_NE(std::string(error.what()).find("pairs.h5"), std::string::npos) << error.what();
  }
}

TEST(AugmentedBatchIterator, BadFrameErrorNamesSampleAndFrame) {
  struct BadDepth : PairSource {
    std::size_t size() const override { return 1; }
    PairRecord read(std::size_t) const override {
      PairRecord record;
      record.meta.sample = "S002C003P004R001A005";
      record.meta.t1 = 7;
      record.meta.t2 = 57;
      for (int t = 0; t < 2; ++t) record.rgb[t] = cv::Mat(48, 80, CV_8UC3, cv::Scalar(1, 2, 3));
      record.depth[0] = cv::Mat(48, 80, CV_16UC1, cv::Scalar(0));
      record.depth[1] = cv::Mat(10, 10, CV_16UC1, cv::Scalar(0));  // not registered onto RGB
      return record;
    }
  } source;
  auto config = small_config(1);
  config.batch_size = 1;
  AugmentedBatchIterator batches(source, config);
  try {
    batches.next();
    FAIL() << "no error";
  } catch (const DataError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("S002C003P004R001A005"), std::string::npos) << message;
    EXPECT_NE(message.find("57"), std::string::npos) << message;
  }
}

TEST(AugmentedBatchIterator, ZeroBatchSizeIsAClearError) {
  const MemoryPairs source(4);
  auto config = small_config(1);
  config.batch_size = 0;
  EXPECT_THROW(AugmentedBatchIterator(source, config), DataError);
}

}  // namespace
}  // namespace timclr::batches

namespace timclr::batches {
namespace {

TEST(BatchPrefetcher, UsesItsOwnArenaAndLeavesProcessWideParallelismAlone) {
  const auto before = tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism);
  const int threads = static_cast<int>(before) + 3;  // more than the process allows: no change asked of TBB
  std::atomic<int> running{0}, widest{0};
  BatchPrefetcher<std::size_t> prefetcher(threads, 6, [&](std::uint64_t, std::size_t index, std::size_t) {
    const int now = ++running;
    for (int seen = widest; now > seen && !widest.compare_exchange_weak(seen, now);) {
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    --running;
    return index * 10;
  });
  EXPECT_EQ(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism), before);
  prefetcher.restart(0, 12);
  for (std::size_t k = 0; k < 12; ++k) {
    const auto batch = prefetcher.next();
    ASSERT_TRUE(batch.has_value());
    EXPECT_EQ(*batch, k * 10);
  }
  EXPECT_FALSE(prefetcher.next().has_value());
  EXPECT_LE(widest, threads);
  EXPECT_EQ(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism), before);
}

TEST(BatchPrefetcher, HandsRecycledBatchesToMakeAndKeepsAtMostPrefetchPlusOne) {
  const std::size_t prefetch = 2;
  std::atomic<int> reused{0};
  BatchPrefetcher<std::vector<int>> prefetcher(1, prefetch,
                                               [&](std::uint64_t, std::size_t index, std::vector<int> reuse) {
                                                 if (!reuse.empty()) ++reused;
                                                 reuse.push_back(static_cast<int>(index));
                                                 return reuse;
                                               });
  for (int k = 0; k < 6; ++k) prefetcher.recycle({100 + k});  // only prefetch + 1 are kept
  prefetcher.restart(0, 8);
  const auto first = prefetcher.next();
  ASSERT_TRUE(first.has_value());
  ASSERT_EQ(first->size(), 2u);  // a kept spare (100, 101 or 102; 103..105 were dropped), refilled
  EXPECT_GE((*first)[0], 100);
  EXPECT_LE((*first)[0], 102);
  EXPECT_EQ((*first)[1], 0);
  while (prefetcher.next()) {
  }
  EXPECT_EQ(reused, static_cast<int>(prefetch + 1));
}

}  // namespace
}  // namespace timclr::batches
