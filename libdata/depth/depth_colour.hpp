#pragma once
// One colour scale for depth wherever timclr draws it (`shards preview`, `labels draw`): 16-bit
// millimetres through OpenCV's TURBO map over [near, far], clipped at both ends, with "no
// reading" (0) black, and a legend strip that says so.
#include <opencv2/core.hpp>

namespace timclr::depth {

// Kinect v2 reads from 0.5 m to about 4.5 m reliably; outside it the colours clip to the ends.
constexpr float kColourNearMm = 500, kColourFarMm = 4500;

// Depth (CV_16UC1, mm) as BGR; 0 is black. Needs far_mm > near_mm.
cv::Mat colorize_depth(const cv::Mat& depth, float near_mm = kColourNearMm, float far_mm = kColourFarMm);

// The scale as one line of `image` (BGR) from `origin` (its top-left): "depth 0.5 m", the colour
// bar, "4.5 m (clipped outside; black = no reading)"; 22 px high, clipped to the image.
void draw_depth_legend(cv::Mat& image, cv::Point origin, float near_mm, float far_mm, const cv::Scalar& text_colour);

}  // namespace timclr::depth
