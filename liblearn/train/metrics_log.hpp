#pragma once
// metrics.jsonl: one JSON object per training step, appended and flushed as it happens. On a
// resume the lines after the checkpoint's step are dropped first, so the file always reads as
// one uninterrupted run. loss.png is drawn from the same records.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace timclr::learn {

class MetricsLog {
 public:
  // Opens `file` for appending after keeping only the records with "step" <= keep_through
  // (all of them are dropped when keep_through is 0).
  MetricsLog(std::filesystem::path file, std::int64_t keep_through);
  void append(const nlohmann::json& record);
  const std::vector<nlohmann::json>& records() const { return records_; }

 private:
  std::filesystem::path file_;
  std::ofstream out_;
  std::vector<nlohmann::json> records_;
};

// A PNG of `key` (and its moving average) against "step" over `records`, atomically written.
void plot_curve(const std::filesystem::path& png, const std::vector<nlohmann::json>& records, const std::string& key,
                const std::string& title);

}  // namespace timclr::learn
