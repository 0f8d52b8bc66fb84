#pragma once
// A generated MA fixture imported into the unified record, shared by the annotation suites.
#include "libdata/annotations/dataset.hpp"
#include "libdata/shards/detection_shard_writer.hpp"
#include "support/test_support.hpp"

namespace timclr::test {

// Writes an MA tree of `images` frames under dir/"ma" and imports it.
annotations::Dataset imported_ma(const ScratchDir& dir, int images);

// Writes `d`'s detection shards into `out`: `size`-pixel letterboxes, `images_per_shard` a file.
shards::DetectionShardSummary write_shards(const annotations::Dataset& d, const std::filesystem::path& out, int size,
                                           int images_per_shard = 512);

}  // namespace timclr::test
