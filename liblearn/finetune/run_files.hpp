#pragma once
// The files of a finetune run directory that other parts read, named once (torch-free: the
// study's report reads them without the detector's code).
namespace timclr::learn {

// RUN_DIR/val-metrics.json: the COCO metrics of --val at the end of the run.
inline constexpr const char* kValMetricsFile = "val-metrics.json";

}  // namespace timclr::learn
