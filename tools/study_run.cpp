// timclr study run STUDY.json --out STUDY_DIR: every step of a study, resumable (study_runner.hpp),
// then its report (study_report.hpp).
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <set>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "libdata/core/directory_lock.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/progress.hpp"
#include "liblearn/study/step_contract.hpp"
#include "liblearn/study/study_plan.hpp"
#include "liblearn/study/study_report.hpp"
#include "liblearn/study/study_runner.hpp"
#include "tools/cli.hpp"
#include "tools/command_check.hpp"
#include "tools/learn_executable.hpp"

namespace timclr::cli {

namespace fs = std::filesystem;

namespace {

[[noreturn]] void refused(const std::string& file, const study::Step& step, const std::string& verb,
                          const std::string& error) {
  fail(file + ": step '" + step.label + "': `" + verb + "` refuses its settings: " + error +
       " (nothing has run; fix the study file or the --set)");
}

// Every command of every step parsed as its verb would parse it (ParseCheck: nothing runs), so
// that a mistyped setting fails now, naming the step and the verb, not when its step comes. The
// learner verbs' commands go to timclr-learn in one `timclr learn check`.
void check_commands(const study::Plan& plan, const std::string& file) {
  std::set<std::vector<std::string>> seen;  // a command line checked once, however many steps share it
  std::vector<std::pair<const study::Step*, const std::vector<std::string>*>> learner;
  for (const auto& step : plan.steps)
    for (const auto& c : step.commands) {
      if (c.args.empty() || !seen.insert(c.args).second) continue;
      const auto checked = check_command(c.args);
      if (checked.outcome == CommandCheck::Outcome::no_verb) fail(file + ": step " + step.label + ": " + checked.error);
      if (checked.outcome == CommandCheck::Outcome::refused) refused(file, step, checked.verb, checked.error);
      if (checked.outcome == CommandCheck::Outcome::in_learn_executable) learner.emplace_back(&step, &c.args);
    }
  if (learner.empty()) return;
  nlohmann::json lines = nlohmann::json::array();
  for (const auto& [_, args] : learner) lines.push_back(*args);
  const auto answer = run_learn_executable({"learn", "check"}, lines.dump());
  nlohmann::json results;
  try {
    results = nlohmann::json::parse(answer.output);
  } catch (const nlohmann::json::exception&) {
  }
  if (answer.status != 0 || !results.is_array() || results.size() != learner.size())
    fail(file + ": the training steps' commands could not be checked: `" + learn_executable(nullptr).string() +
         " learn check` " + (answer.status == 127 ? "could not start" : "exited " + std::to_string(answer.status)) +
         " (timclr-learn, built with TIMCLR_BUILD_LEARN, runs a study's training steps)");
  for (std::size_t k = 0; k < learner.size(); ++k) {
    const auto& r = results[k];
    const auto text = [&](const char* key) {
      return r.is_object() && r.contains(key) && r[key].is_string() ? r[key].get<std::string>() : std::string();
    };
    if (text("outcome") == "no_verb") fail(file + ": step " + learner[k].first->label + ": " + text("error"));
    if (text("outcome") != "parses") refused(file, *learner[k].first, text("verb"), text("error"));
  }
}

// The job verbs' declarations, from timclr-learn (`timclr learn options`).
study::JobOptions job_options() {
  const auto answer = run_learn_executable({"learn", "options"});
  if (answer.status != 0)
    fail("study: `" + learn_executable(nullptr).string() + " learn options` " +
         (answer.status == 127 ? "could not start" : "exited " + std::to_string(answer.status)) +
         ": timclr-learn (built with TIMCLR_BUILD_LEARN) declares the training steps' options and runs them");
  try {
    return study::JobOptions::from_json(nlohmann::json::parse(answer.output), "timclr learn options");
  } catch (const nlohmann::json::exception& e) {
    fail(std::string("study: `timclr learn options` printed no JSON: ") + e.what());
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
    const auto plan = study::load_plan(file, sets, out.empty() ? fs::path("STUDY_DIR") : fs::absolute(out), steps,
                                       study::job_contract(job_options()));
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
