#include "liblearn/study/step_contract.hpp"

#include <cstdlib>
#include <vector>

#include "libdata/core/error.hpp"
#include "libdata/core/options.hpp"
#include "libdata/core/suggest.hpp"
#include "liblearn/finetune/detector_run.hpp"
#include "liblearn/learners/learner.hpp"
#include "liblearn/pretrain/pretrain_job.hpp"

namespace timclr::study {

namespace {

using json = nlohmann::json;
using learn::find_learner;
using learn::finetune_options;
using learn::LearnerInfo;
using learn::learners;
using learn::pretrain_options;

[[noreturn]] void bad(const std::string& file, const std::string& where, const std::string& message) {
  throw DataError(file + ": " + where + ": " + message);
}

// A study writes "max-steps": 300 or "max-steps": "300"; the verb reads both as the text of a
// flag. The value as the declaration's type, when its text is one (else `v`, which typed_option
// then refuses with the wanted type named).
json as_flag_text_would_read(const OptionDecl& d, const json& v) {
  if (!v.is_string()) return v;
  const std::string& t = v.get_ref<const std::string&>();
  if (d.value.is_boolean()) {
    if (t == "true") return true;
    if (t == "false") return false;
    return v;
  }
  if (d.value.is_number() && !t.empty()) {
    char* end = nullptr;
    if (d.value.is_number_integer()) {
      const long long n = std::strtoll(t.c_str(), &end, 10);
      if (*end == '\0') return n;
    } else {
      const double x = std::strtod(t.c_str(), &end);
      if (*end == '\0') return x;
    }
  }
  return v;
}

// Each key of `settings` (but `owned`) is declared in one of `tables`, with a value it takes.
void check_against(const json& settings, const std::set<std::string>& owned,
                   const std::vector<const std::vector<OptionDecl>*>& tables, const std::string& verb,
                   const std::string& file, const std::string& where) {
  std::vector<std::string> names;
  for (const auto* t : tables)
    for (const auto& d : *t) names.push_back(d.name);
  for (const auto& [key, value] : settings.items()) {
    if (owned.count(key)) continue;
    const OptionDecl* decl = nullptr;
    for (const auto* t : tables)
      for (const auto& d : *t)
        if (d.name == key) decl = &d;
    if (decl == nullptr)
      bad(file, where + "." + key, verb + " has no option --" + key + did_you_mean(nearest(key, names), "--"));
    try {
      typed_option(*decl, as_flag_text_would_read(*decl, value), verb);
    } catch (const DataError& e) {
      bad(file, where + "." + key, e.what());
    }
  }
}

}  // namespace

void check_pretrain_step(const json& settings, const std::set<std::string>& owned, const std::string& file,
                         const std::string& where) {
  const std::string learner = settings.contains("learner") && settings["learner"].is_string()
                                  ? settings["learner"].get<std::string>()
                                  : std::string("timclr");
  const LearnerInfo* info = nullptr;
  try {
    info = &find_learner(learner);
  } catch (const DataError& e) {
    bad(file, where + ".learner", e.what());
  }
  check_against(settings, owned, {&pretrain_options(), &info->options}, "timclr pretrain --learner " + learner, file,
                where);
}

void check_pretrain_defaults(const json& settings, const std::set<std::string>& owned, const std::string& file,
                             const std::string& where) {
  if (settings.contains("learner")) return check_pretrain_step(settings, owned, file, where);
  std::vector<const std::vector<OptionDecl>*> tables{&pretrain_options()};
  for (const auto& l : learners()) tables.push_back(&l.options);
  check_against(settings, owned, tables, "timclr pretrain", file, where);
}

void check_finetune_step(const json& settings, const std::set<std::string>& owned, const std::string& file,
                         const std::string& where) {
  check_against(settings, owned, {&finetune_options()}, "timclr finetune", file, where);
}

const StepContract& job_contract() {
  static const StepContract contract{check_pretrain_step, check_pretrain_defaults, check_finetune_step};
  return contract;
}

}  // namespace timclr::study
