#pragma once
// A run's metrics files, appended and flushed as each record comes:
//  - metrics.jsonl: one JSON object per record (a training step, or a validation);
//  - metrics.csv beside it (same stem): the same records as comma-separated columns, for a
//    spreadsheet or pandas.read_csv. The columns are fixed by the first record: "step",
//    "epoch", "loss", "lr" first, then the others in name order; a key that a later record adds
//    is in the JSON lines only.
// On a resume the records after the checkpoint's step are dropped from both first, so the files
// always read as one uninterrupted run. loss.png is drawn from the same records (plot_training).
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace timclr::learn {

class MetricsLog {
 public:
  // Opens `file` (a .jsonl) and its .csv for appending after keeping only the records with
  // "step" <= keep_through (all of them are dropped when keep_through is 0).
  MetricsLog(std::filesystem::path file, std::int64_t keep_through);
  void append(const nlohmann::json& record);
  const std::vector<nlohmann::json>& records() const { return records_; }

 private:
  void write_csv_row(std::ostream& out, const nlohmann::json& record) const;
  std::filesystem::path file_, csv_file_;
  std::ofstream out_, csv_;
  std::vector<std::string> columns_;
  std::vector<nlohmann::json> records_;
};

// The CSV columns of a record: step, epoch, loss, lr (those present) first, then the rest by name.
std::vector<std::string> csv_columns(const nlohmann::json& record);

// What loss.png shows: the total loss (each step, and its moving average over 5 % of the run)
// and each loss term (moving average) on one panel against "step"; the learning rate on a
// second panel, with the validation AP (`validation`: records with "step" and "AP") on its right
// axis when there is one. Axes are labelled. Written atomically.
struct TrainingPlot {
  std::string title;
  std::vector<std::string> terms;  // record keys of the loss terms
};
void plot_training(const std::filesystem::path& png, const std::vector<nlohmann::json>& records,
                   const std::vector<nlohmann::json>& validation, const TrainingPlot& plot);

}  // namespace timclr::learn
