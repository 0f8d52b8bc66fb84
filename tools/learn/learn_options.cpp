// timclr learn options: every job verb's declared options (flag, default, help, range) as JSON,
// from the jobs' own tables: what a study's step settings are checked against at plan time
// (liblearn/study/step_contract.hpp), and what a script may read instead of parsing --help.
#include <iostream>

#include <nlohmann/json.hpp>

#include "libdata/core/options.hpp"
#include "liblearn/finetune/detector_run.hpp"
#include "liblearn/learners/learner.hpp"
#include "liblearn/pretrain/pretrain_job.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

namespace {

// The shape study::JobOptions reads (liblearn/study/step_contract.hpp).
nlohmann::json job_options_json() {
  nlohmann::json learners = nlohmann::json::object();
  for (const auto& l : learn::learners()) learners[l.name] = options_to_json(l.options);
  return {{"pretrain", options_to_json(learn::pretrain_options())},
          {"learners", learners},
          {"finetune", options_to_json(learn::finetune_options())}};
}

}  // namespace

int learn_options(int argc, char** argv) {
  po::options_description options("options");
  auto parsed = parse(argc, argv, "timclr learn options", options);
  if (parsed.exit) return parsed.status;
  std::cout << job_options_json().dump(1) << "\n";
  return 0;
}

}  // namespace timclr::cli
