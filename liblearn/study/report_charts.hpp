#pragma once
// The two charts of a study report (study_report.hpp), drawn with OpenCV from report.json.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

namespace timclr::study {

// One row per arm: a bar at its mean AP, a whisker of ± one std, a dot per run, the value.
cv::Mat draw_arm_chart(const nlohmann::json& report);

// Rows are arms, columns factor subsets; each cell is coloured by the arm's mean AP there
// (viridis, over the range of the table) and shows it.
cv::Mat draw_factor_map(const nlohmann::json& report);

// PNG, written atomically.
void write_png_atomic(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace timclr::study
