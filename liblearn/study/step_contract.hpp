#pragma once
// What a study step may hand the job it runs, checked when the study is planned. A pretrain or
// finetune step's settings become that verb's flags; here they are checked against the verb's
// own declarations, as the verb will check them: pretrain_options() and the options of the
// learner the step names (timclr by default), finetune_options(). A key the verb does not
// declare, a value of another type, or one outside its range fails at `study plan` and
// `study run --dry-run`, naming the study file, the arm's field and the key, not hours later
// when that step's job starts. The flags the study runner sets itself are not checked here
// (study_plan.cpp refuses them in a study file).
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "liblearn/study/study_plan.hpp"

namespace timclr::study {

// The three checks below as make_plan's contract (what `study run` and `study plan` use).
const StepContract& job_contract();

// DataError "FILE: WHERE.KEY: MESSAGE" for the first setting `timclr pretrain` would refuse.
void check_pretrain_step(const nlohmann::json& settings, const std::set<std::string>& owned, const std::string& file,
                         const std::string& where);
// A study's own "pretrain" block, the defaults its arms merge theirs into: each key is an option
// of `timclr pretrain` or of some learner (an arm picks the learner), with a value it takes.
void check_pretrain_defaults(const nlohmann::json& settings, const std::set<std::string>& owned,
                             const std::string& file, const std::string& where);
// The same for `timclr finetune`.
void check_finetune_step(const nlohmann::json& settings, const std::set<std::string>& owned, const std::string& file,
                         const std::string& where);

}  // namespace timclr::study
