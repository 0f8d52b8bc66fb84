#pragma once
// The FrameLoader of a sequence catalog (sequences/sequence_catalog.hpp): RGB from the video or
// the frame files, scaled to the cache's size, and depth in millimetres on the RGB grid.
#include "libdata/pipeline/pair_cache_builder.hpp"
#include "libdata/sequences/sequence_catalog.hpp"

namespace timclr::pipeline {

// `catalog` must outlive the loader.
FrameLoader sequence_frame_loader(const sequences::SequenceCatalog& catalog);

// The shard frame size for working `height`: the aspect ratio of the first sequence's RGB.
// DataError when the catalog holds no sequence.
cv::Size sequence_frame_size(const sequences::SequenceCatalog& catalog, int height);

}  // namespace timclr::pipeline
