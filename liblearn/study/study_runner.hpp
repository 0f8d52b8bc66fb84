#pragma once
// Runs a study's plan: each step's timclr commands, in dependency order, up to --jobs steps at
// once, each command a child process whose output goes to the step's log.txt.
//
// What is on disk (STUDY_DIR/steps/<key>/):
//   step.json      the step's config, inputs and commands
//   progress.json  how many of its commands have finished
//   done.json      written last, atomically: the step is complete (with its wall time)
//   failed.json    the command that failed, its exit status; removed when a rerun succeeds
//   log.txt        every command's output, appended
// A step with done.json is never rerun. Any other step restarts at its first unfinished command:
// a training command whose run folder holds checkpoint.pt continues with --resume (exact, as
// `timclr pretrain` and `finetune` resume), any other output is removed and made again. So a
// kill -9 of the runner (its children die with it: PR_SET_PDEATHSIG) at any point, then the same
// command, recomputes nothing that finished. A failed step is recorded and the steps that do
// not depend on it go on; the run then exits non-zero naming it.
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include "liblearn/study/study_plan.hpp"

namespace timclr::study {

struct RunOptions {
  std::filesystem::path executable;  // the timclr(-learn) that runs the commands
  int jobs = 1;                      // steps at once
  int threads = 0;                   // --threads of each command; 0 = the cores shared among the jobs
  double log_every_s = 30;           // progress line period when stderr is not a terminal
  bool dry_run = false;              // print the steps, their state and commands; run nothing
};

// What run_plan did (not train::RunSummary, the summary of one training run).
struct PlanRunSummary {
  std::size_t steps = 0, done_before = 0, ran = 0;
  std::vector<std::string> failed;  // "key (label): status N, see .../log.txt"
  double seconds = 0;
  bool complete() const { return failed.empty(); }
};

// What a dry run prints after the steps: the time the steps not yet done should take, per step
// kind and in total (one job; --jobs N divides what can run side by side). A kind's speed
// (seconds per unit of work, a step's max-steps) is measured from the steps of that kind already
// done in the plan's store when there are any, else taken from the reference run named in
// `source` (studies/results/table2-small on a 2-core VM); either way it scales with max-steps
// only, not with size, width or batch.
struct Estimate {
  struct Kind {
    std::string kind;
    std::size_t steps = 0;  // not yet done
    double seconds = 0;
    std::string source;  // "measured: 3 done steps in STORE" or the reference
  };
  std::vector<Kind> kinds;
  double seconds = 0;
};
Estimate estimate_plan(const Plan& plan);

// Writes STUDY_DIR/plan.json, then runs every step not yet done. Progress to `log`.
PlanRunSummary run_plan(const Plan& plan, const RunOptions& options, std::ostream& log);

// The state of a step's folder: "done", "failed", "partial" (some commands ran) or "new".
std::string step_state(const Plan& plan, const Step& step);

}  // namespace timclr::study
