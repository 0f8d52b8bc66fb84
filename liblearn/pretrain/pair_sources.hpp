#pragma once
// Pair-source adapters the pretraining job composes over a shard cache: a subset of pairs (the
// videos a run trains on, or the held-out ones), and the augment-only pair mode of the paper's
// ablation (both views from frame t1) so that one combined cache serves all three modes.
#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include "libdata/shards/pair_record.hpp"

namespace timclr::learn {

class SubsetPairs : public shards::PairSource {
 public:
  SubsetPairs(const shards::PairSource& base, std::vector<std::size_t> indices)
      : base_(base), indices_(std::move(indices)) {}
  std::size_t size() const override { return indices_.size(); }
  shards::PairRecord read(std::size_t i) const override { return base_.read(indices_.at(i)); }

 private:
  const shards::PairSource& base_;
  std::vector<std::size_t> indices_;
};

// Both frames of every pair are frame t1 (t2 = t1 in the metadata too).
class SameFramePairs : public shards::PairSource {
 public:
  explicit SameFramePairs(const shards::PairSource& base) : base_(base) {}
  std::size_t size() const override { return base_.size(); }
  shards::PairRecord read(std::size_t i) const override;

 private:
  const shards::PairSource& base_;
};

// True when video `sample` is held out for evaluation at `fraction` (0..1): a pure function of
// the sample id (its XXH3 digest), so a run and its eval agree without sharing state, and all
// pairs of one video fall on the same side (frames of one video share a background).
bool held_out(const std::string& sample, double fraction);
// The uniform draw in [0, 1) behind held_out: a video is held out when it is below the fraction.
double holdout_draw(const std::string& sample);

// The videos a run holds out at `fraction`: those held_out() picks, and when that is none while
// fraction > 0 and there are at least 2 videos, the one with the smallest draw (so that a 10 %
// holdout of 8 videos still holds out one, and a bigger set keeps exactly the videos it had).
std::set<std::string> held_out_videos(const std::set<std::string>& videos, double fraction);

}  // namespace timclr::learn
