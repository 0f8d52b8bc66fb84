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

// Val AP against the finetune step, a line per arm (its runs' mean; arms' "val_curve").
cv::Mat draw_val_curves(const nlohmann::json& report);

// ΔAP against the baseline per label budget (log-spaced x), a line per study arm with its
// hierarchical intervals as whiskers; 0 drawn.
cv::Mat draw_budget_chart(const nlohmann::json& report);

// PNG, written atomically.
void write_png_atomic(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace timclr::study
