// timclr study run STUDY.json --out STUDY_DIR: every step of a study, resumable (study_runner.hpp),
// then its report (study_report.hpp).
#include <filesystem>
#include <iostream>

#include "libdata/core/directory_lock.hpp"
#include "libdata/core/error.hpp"
#include "liblearn/study/study_plan.hpp"
#include "liblearn/study/study_report.hpp"
#include "liblearn/study/study_runner.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

namespace fs = std::filesystem;

int study_run(int argc, char** argv) {
  std::string file, out, steps;
  std::vector<std::string> sets;
  study::RunOptions run;
  study::ReportOptions report;
  bool no_report = false;
  po::options_description options("options");
  options.add_options()("study", po::value(&file)->required(), "study file (studies/*.json, schemas/study.md)")(
      "out", po::value(&out)->required(), "study folder: every intermediate result, plan.json and the report")(
      "steps", po::value(&steps),
      "step store shared by several studies (default STUDY_DIR/steps): a step "
      "another study already made, with the same settings, is reused")(
      "jobs", po::value(&run.jobs)->default_value(1), "steps run side by side (each gets cores / jobs threads)")(
      "threads", po::value(&run.threads)->default_value(0),
      "--threads of each training or eval command (0 = cores / jobs)")(
      "set", po::value(&sets)->composing(),
      "override a setting, PATH=VALUE, repeatable (pretrain.max-steps=2000, arms.timclr.pretrain.lr=0.001)")(
      "dry-run", po::bool_switch(&run.dry_run), "print each step, whether it is done, and its commands; run nothing")(
      "log-every", po::value(&run.log_every_s)->default_value(30), "seconds between progress lines in a log")(
      "no-report", po::bool_switch(&no_report), "do not write the report at the end")(
      "bootstrap", po::value(&report.bootstrap)->default_value(report.bootstrap), "bootstrap replicates of the report");
  po::positional_options_description positional;
  positional.add("study", 1);
  auto parsed = parse(argc, argv, "timclr study run STUDY.json --out STUDY_DIR [--jobs N] [--set PATH=VALUE ...]",
                      options, positional);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    if (run.log_every_s <= 0) fail("--log-every must be above 0 seconds");
    const auto plan = study::load_plan(file, sets, fs::absolute(out), steps);
    std::error_code ec;
    // This executable, by path: rebuilt while a study runs, the link reads "PATH (deleted)", and
    // the steps still to run take the new build.
    std::string self = fs::read_symlink("/proc/self/exe", ec).string();
    if (ec) self = argv[0];
    const std::string deleted = " (deleted)";
    if (self.size() > deleted.size() && self.compare(self.size() - deleted.size(), deleted.size(), deleted) == 0)
      self.resize(self.size() - deleted.size());
    run.executable = self;
    if (run.dry_run) {
      const auto s = study::run_plan(plan, run, std::cout);
      std::cout << s.done_before << " of " << s.steps << " steps done\n";
      return 0;
    }
    const DirectoryLock lock(out, "study run");
    std::cerr << "study " << plan.study.value("name", file) << ": " << plan.steps.size() << " steps, "
              << plan.arms.size() << " arms, into " << out << "\n";
    const auto s = study::run_plan(plan, run, std::cerr);
    std::cerr << "study: " << s.ran << " steps run, " << s.done_before << " were done, " << s.failed.size()
              << " not done, in " << static_cast<long long>(s.seconds) << " s\n";
    if (!s.complete()) {
      for (const auto& f : s.failed) std::cerr << "  " << f << "\n";
      std::cerr << "timclr: error: " << s.failed.size() << " steps did not finish; the same command retries them\n";
      return 1;
    }
    if (!no_report) {
      study::write_report(plan, report, std::cout);
      std::cout << "report: " << (fs::path(out) / "report.md").string() << "\n";
    }
    return 0;
  });
}

}  // namespace timclr::cli
