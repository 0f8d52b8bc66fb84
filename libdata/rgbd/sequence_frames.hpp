#pragma once
// The RGB-D frames of one sequence of a sequence catalog (sequences/sequence_catalog.hpp), as
// load_rgbd_frames (rgbd_frames.hpp) gives NTU RGB+D's: RGB from the video or the frame files,
// scaled to the working size, and depth in millimetres on the RGB grid.
#include <vector>

#include <opencv2/core.hpp>

#include "libdata/rgbd/rgbd_frames.hpp"
#include "libdata/sequences/sequence_catalog.hpp"

namespace timclr::rgbd {

// Frames `indices` (ascending, unique, below sequence.frames) of `sequence` at `size`. DataError
// naming the file, the frame and the sequence when an index is out of order or range, the video
// ends early, or a frame is missing or unreadable.
std::vector<RgbdFrame> load_sequence_frames(const sequences::SequenceCatalog& catalog,
                                            const sequences::Sequence& sequence, const std::vector<long>& indices,
                                            cv::Size size);

// A depth frame of `sequence` in millimetres on an RGB grid of `size` (the working size of the
// source RGB): scaled by depth_scale_mm (0 stays "no reading"), then registered. DataError
// naming the file and frame when it is missing, unreadable or not 16-bit.
cv::Mat depth_on_rgb_grid(const sequences::SequenceCatalog& catalog, const sequences::Sequence& sequence, long frame,
                          cv::Size size);

}  // namespace timclr::rgbd
