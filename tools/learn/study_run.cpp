// timclr study run STUDY.json --out STUDY_DIR: every step of a study, resumable (study_runner.hpp),
// then its report (study_report.hpp).
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <set>

#include "libdata/core/directory_lock.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/progress.hpp"
#include "liblearn/study/step_contract.hpp"
#include "liblearn/study/study_plan.hpp"
#include "liblearn/study/study_report.hpp"
#include "liblearn/study/study_runner.hpp"
#include "tools/cli.hpp"
#include "tools/command.hpp"
#include "tools/learn/learn_options.hpp"

namespace timclr::cli {

namespace fs = std::filesystem;

namespace {

// Every command of every step parsed as its verb would parse it (ParseCheck: nothing runs), so
// that a mistyped setting fails now, naming the step and the verb, not when its step comes.
void check_commands(const study::Plan& plan, const std::string& file) {
  std::set<std::string> seen;  // a command line checked once, however many steps share it
  for (const auto& step : plan.steps)
    for (const auto& c : step.commands) {
      std::string line;
      for (const auto& a : c.args) line += a + '\x1f';
      if (!seen.insert(line).second || c.args.empty()) continue;
      const Command* found = nullptr;
      for (const auto& k : commands()) {
        if (c.args[0] != k.group) continue;
        if (c.args.size() > 1 && c.args[1] == k.verb) {
          found = &k;
          break;
        }
        if (!k.verb[0] && !found) found = &k;
      }
      if (!found || !found->run) fail(file + ": step " + step.label + ": no verb 'timclr " + c.args[0] + "'");
      const std::size_t consumed = found->verb[0] ? 2 : 1;
      std::vector<std::string> args = {"timclr " + std::string(found->group) +
                                       (found->verb[0] ? " " + std::string(found->verb) : "")};
      args.insert(args.end(), c.args.begin() + static_cast<long>(consumed), c.args.end());
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      ParseCheck check;
      const int status = found->run(static_cast<int>(args.size()), argv.data());
      if (status != 0 || !check.error().empty())
        fail(file + ": step '" + step.label + "': `" + args[0] + "` refuses its settings: " +
             (check.error().empty() ? "exit status " + std::to_string(status) : check.error()) +
             " (nothing has run; fix the study file or the --set)");
    }
}

}  // namespace

int study_run(int argc, char** argv) {
  std::string file, out, steps;
  std::vector<std::string> sets;
  study::RunOptions run;
  study::ReportOptions report;
  bool no_report = false;
  po::options_description options("options");
  options.add_options()("study", po::value(&file)->required(), "study file (studies/*.json, schemas/study.md)")(
      "out", po::value(&out),
      "study folder: every intermediate result, plan.json and the report (not needed with --dry-run)")(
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
    if (out.empty() && !run.dry_run) fail("--out STUDY_DIR is required (the study folder); --dry-run needs none");
    // A dry run without --out shows the commands under the placeholder STUDY_DIR.
    const auto plan =
        study::load_plan(file, sets, out.empty() ? fs::path("STUDY_DIR") : fs::absolute(out), steps,
                         study::job_contract(study::JobOptions::from_json(job_options_json(), "timclr learn options")));
    check_commands(plan, file);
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
      std::cout << s.done_before << " of " << s.steps << " steps done; every command's settings parse\n";
      const auto e = study::estimate_plan(plan);
      if (!e.kinds.empty()) {
        std::cout << "estimate for the " << s.steps - s.done_before << " steps to run, one job"
                  << " (scaled by max-steps only, not by size, width or batch):\n";
        for (const auto& k : e.kinds)
          std::cout << "  " << std::left << std::setw(9) << k.kind << std::right << std::setw(4) << k.steps
                    << " steps  " << clock_text(k.seconds) << "  (" << k.source << ")\n";
        std::cout << "  total          " << clock_text(e.seconds);
        if (run.jobs > 1) std::cout << ", at best " << clock_text(e.seconds / run.jobs) << " with --jobs " << run.jobs;
        std::cout << "\n";
      }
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
      std::cerr
          << "timclr: error: " << s.failed.size()
          << " steps did not finish; the same command retries them, once the cause in each step's log.txt is fixed\n";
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
