#include "libdata/pairs/plan_options.hpp"

#include "libdata/core/error.hpp"

namespace timclr::pairs {

std::string to_string(PairMode mode) {
  switch (mode) {
    case PairMode::kCombined:
      return "combined";
    case PairMode::kAugmentOnly:
      return "augment-only";
    case PairMode::kNaturalOnly:
      return "natural-only";
  }
  return "combined";
}

PairMode parse_pair_mode(const std::string& text) {
  for (PairMode m : {PairMode::kCombined, PairMode::kAugmentOnly, PairMode::kNaturalOnly})
    if (to_string(m) == text) return m;
  fail("unknown pair mode '" + text + "' (expected combined, augment-only or natural-only)");
}

void validate(const PlanOptions& o) {
  if (o.delta_t < 0) fail("delta_t must be >= 0 (got " + std::to_string(o.delta_t) + ")");
  if (o.total_pairs < 0) fail("total_pairs must be >= 0 (got " + std::to_string(o.total_pairs) + ")");
  if (o.total_pairs == 0 && o.pairs_per_video < 1)
    fail("pairs_per_video must be >= 1 (got " + std::to_string(o.pairs_per_video) + ")");
}

}  // namespace timclr::pairs
