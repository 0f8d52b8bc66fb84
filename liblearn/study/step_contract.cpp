#include "liblearn/study/step_contract.hpp"

#include <cstdlib>
#include <vector>

#include "libdata/core/error.hpp"
#include "libdata/core/options.hpp"
#include "libdata/core/suggest.hpp"

namespace timclr::study {

namespace {

using json = nlohmann::json;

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

JobOptions JobOptions::from_json(const json& j, const std::string& where) {
  if (!j.is_object() || !j.contains("pretrain") || !j.contains("finetune") || !j.contains("learners") ||
      !j["learners"].is_object() || j["learners"].empty())
    fail(where + ": expected {\"pretrain\": [...], \"learners\": {...}, \"finetune\": [...]}");
  JobOptions o;
  o.pretrain = options_from_json(j["pretrain"], where + ".pretrain");
  o.finetune = options_from_json(j["finetune"], where + ".finetune");
  for (const auto& [name, decls] : j["learners"].items())
    o.learners[name] = options_from_json(decls, where + ".learners." + name);
  return o;
}

void check_pretrain_step(const JobOptions& options, const json& settings, const std::set<std::string>& owned,
                         const std::string& file, const std::string& where) {
  const std::string learner = settings.contains("learner") && settings["learner"].is_string()
                                  ? settings["learner"].get<std::string>()
                                  : std::string("timclr");
  const auto it = options.learners.find(learner);
  if (it == options.learners.end()) {
    std::string known;
    for (const auto& [name, _] : options.learners) known += (known.empty() ? "" : ", ") + name;
    bad(file, where + ".learner",
        "unknown learner '" + learner + "' (known: " + known + "; see timclr pretrain --list-learners)");
  }
  check_against(settings, owned, {&options.pretrain, &it->second}, "timclr pretrain --learner " + learner, file, where);
}

void check_pretrain_defaults(const JobOptions& options, const json& settings, const std::set<std::string>& owned,
                             const std::string& file, const std::string& where) {
  if (settings.contains("learner")) return check_pretrain_step(options, settings, owned, file, where);
  std::vector<const std::vector<OptionDecl>*> tables{&options.pretrain};
  for (const auto& [_, decls] : options.learners) tables.push_back(&decls);
  check_against(settings, owned, tables, "timclr pretrain", file, where);
}

void check_finetune_step(const JobOptions& options, const json& settings, const std::set<std::string>& owned,
                         const std::string& file, const std::string& where) {
  check_against(settings, owned, {&options.finetune}, "timclr finetune", file, where);
}

StepContract job_contract(const JobOptions& options) {
  return {[options](const json& s, const std::set<std::string>& owned, const std::string& file,
                    const std::string& where) { check_pretrain_step(options, s, owned, file, where); },
          [options](const json& s, const std::set<std::string>& owned, const std::string& file,
                    const std::string& where) { check_pretrain_defaults(options, s, owned, file, where); },
          [options](const json& s, const std::set<std::string>& owned, const std::string& file,
                    const std::string& where) { check_finetune_step(options, s, owned, file, where); }};
}

}  // namespace timclr::study
