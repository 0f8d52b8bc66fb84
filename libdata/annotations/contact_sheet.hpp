#pragma once
// A contact sheet for checking a conversion by eye: each image's boxes drawn on the RGB image and
// on its depth, side by side; depth in the colour scale every timclr picture shares
// (depth/depth_colour.hpp: 0.5 to 4.5 m, black = no reading), with its legend under the tiles.
#include <string>

#include <opencv2/core.hpp>

#include "libdata/annotations/dataset.hpp"

namespace timclr::annotations {

// Up to `count` images spread evenly over the dataset, each pair scaled to `tile_width` per
// half; missing or unreadable images are drawn as a grey tile naming the problem. With
// `color_by` (a factor name), boxes are coloured by that factor's value (of the box, else of its
// image; fractions in [0, 1] binned in fifths) and labelled "class value", and each tile is
// captioned with its image's categorical factors that are set (not "none" or "normal").
cv::Mat contact_sheet(const Dataset& dataset, int count, int tile_width = 320, const std::string& color_by = {});

// Encodes as PNG and writes atomically.
void write_contact_sheet(const fs::path& path, const cv::Mat& sheet);

}  // namespace timclr::annotations
