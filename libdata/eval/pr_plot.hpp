#pragma once
// The precision-recall plot of a COCO evaluation (area all, 100 detections per image): the
// mean over categories at IoU 0.50, 0.75 and averaged over 0.50:0.95, plus each category's
// curve at IoU 0.50 in a light shade, with AP in the legend.
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>

#include "libdata/eval/coco_evaluator.hpp"

namespace timclr::eval {

// The plot as a CV_8UC3 BGR image of `width` x `height` pixels; `title` is printed on top.
cv::Mat draw_precision_recall(const CocoMetrics& metrics, const std::string& title, int width = 720, int height = 540);

// Draws and writes it as PNG, atomically.
void write_precision_recall_png(const std::filesystem::path& path, const CocoMetrics& metrics,
                                const std::string& title);

}  // namespace timclr::eval
