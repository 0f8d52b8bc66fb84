#pragma once
// A contact sheet of a pair source for people to look at: per pair, both frames with their depth
// colour-mapped, and the two augmented views the trainer would see.
#include <cstddef>
#include <cstdint>
#include <filesystem>

#include <opencv2/core.hpp>

#include "libdata/augment/view_params.hpp"
#include "libdata/depth/depth_colour.hpp"
#include "libdata/shards/pair_record.hpp"

namespace timclr::shards {

struct PreviewConfig {
  std::size_t pairs = 8;   // rows; spread evenly over the source
  std::uint64_t seed = 0;  // augmentation keys (seed, epoch, pair, view), as in training
  std::uint64_t epoch = 0;
  int cell_height = 160;                       // every image is scaled to this height
  float depth_near_mm = depth::kColourNearMm;  // colour range (depth/depth_colour.hpp)
  float depth_far_mm = depth::kColourFarMm;
  augment::AugmentConfig augment;
};

// Depth is drawn with depth::colorize_depth (libdata/depth/depth_colour.hpp), the scale every
// depth picture of timclr shares.

// The sheet (CV_8UC3, BGR for cv::imwrite): a title row naming the columns, then per pair a label
// (pair index, sample id, t1, t2) above t1 RGB, t1 depth, t2 RGB, t2 depth, view 1 RGB, view 1
// depth, view 2 RGB, view 2 depth; last a legend row (the depth colour scale, near to far).
// Pair rows = min(config.pairs, source.size()). DataError when the source is empty or
// config.pairs is 0; a pair that fails to read throws its own DataError.
cv::Mat render_contact_sheet(const PairSource& source, const PreviewConfig& config);

// render_contact_sheet written as PNG to `out` atomically. Returns the number of pair rows.
std::size_t write_contact_sheet(const PairSource& source, const PreviewConfig& config,
                                const std::filesystem::path& out);

}  // namespace timclr::shards
