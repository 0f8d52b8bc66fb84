#pragma once
// `timclr study report STUDY_DIR`: the scores of every finished run of a study, from the COCO
// results each eval step wrote and the test split's ground truth, as
//   report.json  everything below, machine-readable (timings apart, under "timings")
//   report.md    per arm AP / AP50 as mean ± std over its runs, on the whole test split and
//                per factor; each arm's AP difference to the baseline and to the reference arm
//                with a 95 % paired-bootstrap interval over test images, pooled over seeds;
//                Kruskal-Wallis across the arms and Dunn's pairwise tests (Bonferroni); the
//                encoders' retrieval scores; wall time per arm and per kind of step
//   ap.png       AP per arm, mean ± std, each run a dot
//   factors.png  factor x arm heat map of mean AP
//
// Factor subsets (schemas/study.md): an image-level factor (light, cast, depth_defects) puts an
// image in "light=low"; a box-level one (occlusion, pose, aid, truncation, occluder) puts it in
// "occlusion=heavy" when any of its boxes has that value. A subset is scored as its own test set
// (COCO AP over its images); subsets of fewer than 10 images are left out.
//
// Paired bootstrap: each replicate draws the test images with replacement (the same draw for
// every run), scores every run on it, and takes mean(arm's runs) - mean(other arm's runs); the
// interval is the 2.5 and 97.5 % quantiles of that difference. Runs that have not finished are
// left out and the arm is marked incomplete.
#include <cstdint>
#include <filesystem>
#include <ostream>

#include <nlohmann/json.hpp>

#include "liblearn/study/study_plan.hpp"

namespace timclr::study {

struct ReportOptions {
  // Replicates (0: no intervals). Each scores every run afresh (about 20 ms a run at 432 test
  // images on this project's 2-core machine): 200 keep a 36-run report near a minute.
  int bootstrap = 200;
  std::uint64_t seed = 0;  // of the replicates' draws
};

// The report's contents (report.json). DataError when no run of the study has finished.
nlohmann::json make_report(const Plan& plan, const ReportOptions& options);

// Writes report.json, report.md, ap.png and factors.png into the study folder (each atomically)
// and prints the arms table to `out`.
nlohmann::json write_report(const Plan& plan, const ReportOptions& options, std::ostream& out);

// report.md from report.json.
std::string report_markdown(const nlohmann::json& report);

}  // namespace timclr::study
