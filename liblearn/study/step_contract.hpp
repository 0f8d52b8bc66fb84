#pragma once
// What a study step may hand the job it runs, checked when the study is planned. A pretrain or
// finetune step's settings become that verb's flags; here they are checked against the verb's
// own declarations, as the verb will check them: `timclr pretrain`'s options and the options of
// the learner the step names (timclr by default), `timclr finetune`'s. A key the verb does not
// declare, a value of another type, or one outside its range fails at `study plan` and
// `study run --dry-run`, naming the study file, the arm's field and the key, not hours later
// when that step's job starts. The flags the study runner sets itself are not checked here
// (study_plan.cpp refuses them in a study file).
//
// No libtorch: the declarations arrive as data (JobOptions), as `timclr learn options` prints
// them from the jobs' own tables.
#include <map>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "libdata/core/options.hpp"
#include "liblearn/study/study_plan.hpp"

namespace timclr::study {

// The options the job verbs declare: {"pretrain": [...], "learners": {"timclr": [...], ...},
// "finetune": [...]}, each list as options_to_json writes it.
struct JobOptions {
  std::vector<OptionDecl> pretrain, finetune;
  std::map<std::string, std::vector<OptionDecl>> learners;  // by learner name
  // DataError naming `where` on another shape.
  static JobOptions from_json(const nlohmann::json& j, const std::string& where);
};

// The three checks below as make_plan's contract (what `study run` and `study plan` use).
StepContract job_contract(const JobOptions& options);

// DataError "FILE: WHERE.KEY: MESSAGE" for the first setting `timclr pretrain` would refuse.
void check_pretrain_step(const JobOptions& options, const nlohmann::json& settings, const std::set<std::string>& owned,
                         const std::string& file, const std::string& where);
// A study's own "pretrain" block, the defaults its arms merge theirs into: each key is an option
// of `timclr pretrain` or of some learner (an arm picks the learner), with a value it takes.
void check_pretrain_defaults(const JobOptions& options, const nlohmann::json& settings,
                             const std::set<std::string>& owned, const std::string& file, const std::string& where);
// The same for `timclr finetune`.
void check_finetune_step(const JobOptions& options, const nlohmann::json& settings, const std::set<std::string>& owned,
                         const std::string& file, const std::string& where);

}  // namespace timclr::study
