// timclr study report STUDY_DIR: report.md / report.json / ap.png / factors.png of the runs that
// have finished (study_report.hpp).
#include <filesystem>
#include <iostream>

#include "liblearn/study/study_plan.hpp"
#include "liblearn/study/study_report.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

namespace fs = std::filesystem;

int study_report(int argc, char** argv) {
  std::string dir;
  study::ReportOptions report;
  po::options_description options("options");
  options.add_options()("study", po::value(&dir)->required(), "study folder (timclr study run --out)")(
      "bootstrap", po::value(&report.bootstrap)->default_value(report.bootstrap),
      "bootstrap replicates (0 = no intervals)")("seed", po::value(&report.seed)->default_value(report.seed),
                                                 "seed of the bootstrap draws");
  po::positional_options_description positional;
  positional.add("study", 1);
  auto parsed = parse(argc, argv, "timclr study report STUDY_DIR [--bootstrap N]", options, positional);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    study::write_report(study::read_plan(dir), report, std::cout);
    std::cout << "report: " << (fs::path(dir) / "report.md").string() << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
