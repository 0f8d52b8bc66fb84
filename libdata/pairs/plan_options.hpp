#pragma once
// What decides a pair plan: delta_t, pairs per video (or total pairs), the pair mode and the seed.
// One struct, shared by the plan, the cache builder, the manifest's build parameters and the shard
// attributes (shards::BuildParameters holds it), and the source of the CLI's defaults.
#include <cstdint>
#include <string>

namespace timclr::pairs {

// combined: natural pair (t1, t1 + delta_t), augmented at read time (the paper's best);
// augment-only: t2 = t1 (two augmentations of one frame); natural-only: the two frames, no
// augmentation. The plan differs only in t2; combined and natural-only plans are identical.
enum class PairMode { kCombined, kAugmentOnly, kNaturalOnly };

// The name stored in manifests and shard attributes: "combined", "augment-only", "natural-only".
std::string to_string(PairMode mode);
// The mode of one of those names; DataError listing the valid names otherwise.
PairMode parse_pair_mode(const std::string& text);

struct PlanOptions {
  long delta_t = 50;
  long pairs_per_video = 4;  // used when total_pairs == 0
  long total_pairs = 0;      // > 0: spread this many pairs over the eligible samples
  PairMode mode = PairMode::kCombined;
  std::uint64_t seed = 0;
};

// DataError naming the value (by its manifest name: delta_t, pairs_per_video, total_pairs) when
// delta_t < 0, pairs_per_video < 1 or total_pairs < 0.
void validate(const PlanOptions& options);

}  // namespace timclr::pairs
