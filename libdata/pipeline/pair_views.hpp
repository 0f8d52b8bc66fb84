#pragma once
// Views materialised at build time (`pairs build --views V`) for users who train outside C++:
// for each pair, V view pairs drawn with libdata/augment exactly as the online reader would.
#include <cstdint>

#include "libdata/augment/view_params.hpp"
#include "libdata/shards/pair_chunks.hpp"

namespace timclr::pipeline {

// Fills out.view_rgb / out.view_depth with `views` view pairs of `pair`: view pair v holds view 0
// of frame t1 and view 1 of frame t2, drawn with StreamKey{seed, epoch = v, plan_pair, view}.
// Chunk layout [views, 2, S, S, 3] / [views, 2, S, S], shuffled and deflated.
void encode_views(const shards::PairRecord& pair, int views, const augment::AugmentConfig& config, std::uint64_t seed,
                  std::uint64_t plan_pair, int deflate_level, shards::EncodedPair& out);

}  // namespace timclr::pipeline
