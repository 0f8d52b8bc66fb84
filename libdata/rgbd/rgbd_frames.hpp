#pragma once
// "Give me RGB-D frames t1, t2, ... of sample X at size WxH, registered": the call the pair
// builder makes. The video is decoded once, sequentially, keeping only the asked frames
// (scaled at decode time); each depth frame is read and warped onto the RGB grid.
// This module sits above ntu/ (the catalog) and registration/ (the depth-to-colour map), which
// does not depend on it: loading a registered frame needs both, neither needs the loader.
#include <vector>

#include <opencv2/core.hpp>

#include "libdata/ntu/catalog.hpp"
#include "libdata/registration/depth_to_color.hpp"

namespace timclr::rgbd {

struct RgbdFrame {
  long index = 0;
  cv::Mat rgb;    // CV_8UC3, RGB order, `size`
  cv::Mat depth;  // CV_16UC1, millimetres on the RGB grid, 0 = no reading
};

// The working size for a working height: the width keeps the source's aspect ratio (full HD by
// default) and is rounded to an even number. height 256 -> 456x256.
cv::Size working_size(int height, cv::Size source = {1920, 1080});

// Loads frames `indices` (ascending, unique, each < entry.usable_frames) of one sample.
// DataError naming the sample and frame when the video ends early, a depth frame is missing or
// malformed, or the indices are invalid.
std::vector<RgbdFrame> load_rgbd_frames(const ntu::Catalog& catalog, const ntu::CatalogEntry& entry,
                                        const std::vector<long>& indices, cv::Size size,
                                        const registration::DepthToColorMap& map, int decoder_threads = 1);

}  // namespace timclr::rgbd
