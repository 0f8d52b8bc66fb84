#pragma once
// A contact sheet for checking a conversion by eye: each image's boxes drawn on the RGB image and
// on its colour-mapped depth, side by side.
#include <opencv2/core.hpp>

#include "libdata/annotations/dataset.hpp"

namespace timclr::annotations {

// Up to `count` images spread evenly over the dataset, each pair scaled to `tile_width` per
// half; missing or unreadable images are drawn as a grey tile naming the problem.
cv::Mat contact_sheet(const Dataset& dataset, int count, int tile_width = 320);

// Encodes as PNG and writes atomically.
void write_contact_sheet(const fs::path& path, const cv::Mat& sheet);

}  // namespace timclr::annotations
