#pragma once
// In-memory inputs for the pair-cache builder's tests (through its FrameLoader seam): a catalog
// of n videos, frames whose pixels encode (sample, frame), and small build options.
#include <filesystem>
#include <string>
#include <vector>

#include "libdata/ntu/catalog.hpp"
#include "libdata/pipeline/pair_cache_builder.hpp"

namespace timclr::test {

// n catalog entries over two setups, three cameras and up to 60 actions; entry i has
// 60 + 7 i usable frames.
std::vector<ntu::CatalogEntry> catalog_entries(int n);

// A FrameLoader: RGB (t, performer, row + col) and depth 1000 + 10 t + performer, so that a
// misplaced frame is detected.
std::vector<rgbd::RgbdFrame> encoded_frames(const ntu::CatalogEntry& e, const std::vector<long>& frames, cv::Size size);

// Δt 20, 3 pairs per video, 16 x 24 frames, 4 pairs a shard, 2 threads, default registration.
pipeline::PairCacheOptions small_cache_options(const std::filesystem::path& out);

// The shard digests a cache's manifest lists, in order.
std::vector<std::string> cache_digests(const std::filesystem::path& dir);

}  // namespace timclr::test
