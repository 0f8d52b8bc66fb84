#include "liblearn/study/study_plan.hpp"

#include <algorithm>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/json_fields.hpp"
#include "libdata/core/suggest.hpp"

namespace timclr::study {

namespace {

using nlohmann::json;

// Bumped when the commands a step runs change meaning, so that old results are not reused.
constexpr int kRecipe = 1;

// The flags the runner sets itself, per command.
const std::set<std::string> kArmFields = {"name",  "label",        "pretrain", "finetune", "eval",
                                          "seeds", "train-images", "baseline", "reference"};
const std::set<std::string> kOwnedPretrain = {"shards", "out", "seed", "threads", "resume", "config"};
const std::set<std::string> kOwnedFinetune = {"data",   "val",  "out",      "seed",       "threads",    "resume",
                                              "config", "init", "init-rgb", "init-depth", "init-fusion"};
const std::set<std::string> kOwnedEval = {"model", "data", "split", "out", "results", "pr-plot", "threads", "testset"};

[[noreturn]] void bad(const std::string& file, const std::string& where, const std::string& message) {
  fail(file + ": " + where + ": " + message);
}

// The optional whole-number fields of a study file: `j[key]` when present, `fallback` when absent; a
// present value of another type is a DataError naming the file and the field (strings: text_or in
// core/json_fields.hpp; nlohmann's value() would throw its type_error: fuzzing finding 14).
int whole_or(const json& j, const char* key, int fallback, const std::string& file, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) return fallback;
  const auto n = integer_in(j[key], 0, std::numeric_limits<int>::max());
  if (!n) bad(file, where.empty() ? key : where + "." + key, "expected a whole number, at least 0");
  return static_cast<int>(*n);
}

// Every key of `object` is one of `known`; an unknown one fails naming it, with the nearest.
void only_keys(const json& object, const std::vector<std::string>& known, const std::string& file,
               const std::string& where) {
  for (const auto& [k, v] : object.items())
    if (std::find(known.begin(), known.end(), k) == known.end()) {
      std::string list;
      for (const auto& n : known) list += (list.empty() ? "" : ", ") + n;
      bad(file, where + "." + k, "unknown field" + did_you_mean(nearest(k, known)) + "; the fields are " + list);
    }
}

const json& object_at(const json& parent, const std::string& key, const std::string& file, const std::string& where) {
  static const json empty = json::object();
  if (!parent.contains(key) || parent[key].is_null()) return empty;
  if (!parent[key].is_object()) bad(file, where + "." + key, "expected an object of settings");
  return parent[key];
}

// Settings of `over` replace those of `base`; a null removes one.
json merged(const json& base, const json& over) {
  json out = base;
  for (const auto& [k, v] : over.items()) {
    if (v.is_null())
      out.erase(k);
    else
      out[k] = v;
  }
  return out;
}

// {"max-steps": 300, "verify": false} -> --max-steps 300 --verify false (keys in sorted order).
std::vector<std::string> flags(const json& settings, const std::set<std::string>& owned, const std::string& file,
                               const std::string& where) {
  std::vector<std::string> out;
  for (const auto& [k, v] : settings.items()) {
    if (owned.count(k)) bad(file, where + "." + k, "the study runner sets --" + k + " itself");
    if (k.empty() || k[0] == '-') bad(file, where + "." + k, "write the flag's name without dashes");
    if (v.is_object() || v.is_array()) bad(file, where + "." + k, "expected a string, number or boolean");
    out.push_back("--" + k);
    out.push_back(v.is_string() ? v.get<std::string>() : v.dump());
  }
  return out;
}

// A finetune step's encoder input for `branch` is named by the flag that hands it over.
std::string init_flag(const std::string& branch) { return branch == "all" ? "init" : "init-" + branch; }

// The name a plan.json written before inputs had names gives input `k` of a `kind` step (they
// were listed in this order).
std::string positional_input_name(const std::string& kind, std::size_t k) {
  if (kind == "budget") return "people";
  if (kind == "pretrain") return "pairs";
  if (kind == "finetune") return k == 0 ? "data" : "init-" + std::to_string(k);
  if (kind == "eval") return k == 0 ? "finetune" : "people";
  return "input-" + std::to_string(k);
}

// The keys the digest names (the inputs' keys in order: a step's key does not depend on the
// names its inputs are read by, so studies planned before the names keep their folders).
std::string digest_key(const std::string& kind, const json& config, const std::vector<StepInput>& inputs) {
  std::vector<std::string> keys;
  for (const auto& in : inputs) keys.push_back(in.key);
  const json keyed = {{"kind", kind}, {"recipe", kRecipe}, {"config", config}, {"inputs", keys}};
  return kind + "-" + bytes_digest(keyed.dump()).substr(0, 12);
}

// Seeds are 0 .. kSeeds - 1, so that an arm without pretraining can give its detector the seed
// kSeeds x pretraining seed + finetuning seed: one distinct detector per (p, f).
constexpr int kSeeds = 100;

std::vector<int> seeds_at(const json& seeds, const char* which, const std::vector<int>& fallback,
                          const std::string& file, const std::string& where) {
  if (!seeds.contains(which)) return fallback;
  const json& s = seeds[which];
  if (!s.is_array() || s.empty()) bad(file, where + "." + which, "expected a non-empty list of seeds");
  std::vector<int> out;
  for (const auto& v : s) {
    const auto seed = integer_in(v, 0, kSeeds - 1);
    if (!seed) bad(file, where + "." + which, "seeds are whole numbers 0.." + std::to_string(kSeeds - 1));
    out.push_back(static_cast<int>(*seed));
  }
  if (std::set<int>(out.begin(), out.end()).size() != out.size()) bad(file, where + "." + which, "a seed repeats");
  return out;
}

// Label budgets: a whole number, "all" (the whole train split, given as 0), or a non-empty list
// of them, none repeated.
std::vector<std::size_t> budgets_at(const json& holder, const std::string& file, const std::string& where) {
  if (!holder.contains("train-images")) return {};
  const json& b = holder["train-images"];
  const json list = b.is_array() ? b : json::array({b});
  if (list.empty()) bad(file, where + ".train-images", "expected a number of images or a non-empty list of them");
  std::vector<std::size_t> out;
  for (const auto& v : list) {
    if (v == "all") {
      out.push_back(0);
      continue;
    }
    if (!v.is_number_integer() || v.get<long long>() < 1)
      bad(file, where + ".train-images",
          "budgets are whole numbers of images, at least 1, or \"all\" (got " + v.dump() + ")");
    out.push_back(v.get<std::size_t>());
  }
  if (std::set<std::size_t>(out.begin(), out.end()).size() != out.size())
    bad(file, where + ".train-images", "a budget repeats");
  return out;
}

double work_of(const json& settings) {
  if (settings.contains("max-steps") && settings["max-steps"].is_number() && settings["max-steps"].get<double>() > 0)
    return settings["max-steps"].get<double>();
  return 1;
}

std::string ratio_text(const json& split, const std::string& file) {
  std::string out;
  double sum = 0;
  for (const char* part : {"train", "val", "test"}) {
    if (!split.contains(part) || !split[part].is_number() || split[part].get<double>() <= 0)
      bad(file, std::string("data.people.split.") + part, "expected a fraction above 0");
    sum += split[part].get<double>();
    std::ostringstream v;
    v << split[part].get<double>();
    out += (out.empty() ? "" : ",") + std::string(part) + "=" + v.str();
  }
  if (sum > 1 + 1e-9) bad(file, "data.people.split", "the fractions add up to more than 1");
  return out;
}

class Planner {
 public:
  Planner(Plan& plan, std::string file, const StepContract& contract)
      : plan_(plan), file_(std::move(file)), contract_(contract) {}

  std::string add(Step step) {
    step.key = digest_key(step.kind, step.config, step.inputs);
    const std::string key = step.key;
    if (!index_.count(key)) {
      index_[key] = plan_.steps.size();
      plan_.steps.push_back(std::move(step));
    }
    return key;
  }

  std::string dir(const std::string& key, const std::string& rel = "") const {
    const auto p = plan_.folder(key) / rel;
    return rel.empty() ? plan_.folder(key).string() : p.string();
  }

  std::string pairs_step(const json& data) {
    const json& synth = object_at(data, "synth", file_, "data.pairs");
    const json& build = object_at(data, "build", file_, "data.pairs");
    // `ntu index`'s own settings (e.g. {"depth": "full"}: the unmasked room), when the study gives any.
    const json index = data.contains("index") ? object_at(data, "index", file_, "data.pairs") : json::object();
    Step s;
    s.kind = "pairs";
    s.config = {{"synth", synth}, {"build", build}};
    if (!index.empty()) s.config["index"] = index;
    s.label = "data: synthetic NTU pair cache";
    s.key = digest_key(s.kind, s.config, s.inputs);
    auto args = [&](std::vector<std::string> a, const json& settings, const std::set<std::string>& owned,
                    const std::string& where) {
      const auto f = flags(settings, owned, file_, where);
      a.insert(a.end(), f.begin(), f.end());
      return a;
    };
    s.commands = {
        {args({"synth", "ntu", "--out", dir(s.key, "ntu")}, synth, {"out"}, "data.pairs.synth"), "ntu"},
        {args({"ntu", "index", "--root", dir(s.key, "ntu"), "--out", dir(s.key, "catalog.json")}, index,
              {"root", "out", "threads"}, "data.pairs.index")},
        {{"ntu", "register", "--catalog", dir(s.key, "catalog.json"), "--out", dir(s.key, "registration.json")}},
        {args({"pairs", "build", "--root", dir(s.key, "ntu"), "--catalog", dir(s.key, "catalog.json"), "--registration",
               dir(s.key, "registration.json"), "--out", dir(s.key, "pairs")},
              build, {"root", "catalog", "registration", "out", "threads"}, "data.pairs.build"),
         "", true},
    };
    return add(std::move(s));
  }

  std::string people_step(const json& data) {
    const json& synth = object_at(data, "synth", file_, "data.people");
    if (!data.contains("split"))
      bad(file_, "data.people.split", "missing (e.g. {\"train\": 0.25, \"val\": 0.1, \"test\": 0.65})");
    const std::string ratios = ratio_text(data["split"], file_);
    const int split_seed = whole_or(data, "split-seed", 0, file_, "data.people");
    const int size = whole_or(data, "size", 128, file_, "data.people");
    Step s;
    s.kind = "people";
    s.config = {{"synth", synth}, {"split", data["split"]}, {"split-seed", split_seed}, {"size", size}};
    s.label = "data: synthetic people set, split, train/val shards";
    s.key = digest_key(s.kind, s.config, s.inputs);
    std::vector<std::string> make = {"synth", "people", "--out", dir(s.key, "people")};
    const auto f = flags(synth, {"out"}, file_, "data.people.synth");
    make.insert(make.end(), f.begin(), f.end());
    const std::string side = std::to_string(size);
    s.commands = {
        {make, "people"},
        {{"labels", "import", "--format", "ma", "--root", dir(s.key, "people"), "--out", dir(s.key, "people.json")}},
        {{"labels", "relabel", dir(s.key, "people.json"), "--map", "ma-person", "--out", dir(s.key, "person.json")}},
        {{"labels", "split", dir(s.key, "person.json"), "--ratios", ratios, "--group-by", "none", "--seed",
          std::to_string(split_seed), "--out", dir(s.key, "split.json")}},
        {{"labels", "shards", dir(s.key, "split.json"), "--split", "train", "--size", side, "--out",
          dir(s.key, "train")},
         "train"},
        {{"labels", "shards", dir(s.key, "split.json"), "--split", "val", "--size", side, "--out", dir(s.key, "val")},
         "val"},
    };
    return add(std::move(s));
  }

  // The first `images` train images of the people set in the order keyed by `order_seed`.
  std::string budget_step(std::size_t images, std::uint64_t order_seed, int size) {
    Step s;
    s.kind = "budget";
    s.config = {{"train-images", images}, {"order-seed", order_seed}, {"size", size}};
    s.inputs = {{"people", plan_.people}};
    s.label = "data: " + std::to_string(images) + " labelled train images";
    s.key = digest_key(s.kind, s.config, s.inputs);
    s.commands = {
        {{"labels", "shards", dir(plan_.people, "split.json"), "--split", "train", "--images", std::to_string(images),
          "--order-seed", std::to_string(order_seed), "--size", std::to_string(size), "--out", dir(s.key, "train")},
         "train"}};
    return add(std::move(s));
  }

  std::string pretrain_step(const json& settings, int seed, const std::string& pairs, const std::string& label,
                            const std::string& where) {
    Step s;
    s.kind = "pretrain";
    s.config = {{"settings", settings}, {"seed", seed}};
    s.inputs = {{"pairs", pairs}};
    s.label = label + ": pretrain";
    s.work = work_of(settings);
    s.key = digest_key(s.kind, s.config, s.inputs);
    std::vector<std::string> train = {"pretrain",        "--shards", dir(pairs, "pairs"), "--out",
                                      dir(s.key, "run"), "--seed",   std::to_string(seed)};
    if (contract_.pretrain) contract_.pretrain(settings, kOwnedPretrain, file_, where);
    const auto f = flags(settings, kOwnedPretrain, file_, where);
    train.insert(train.end(), f.begin(), f.end());
    StepCommand run{train, "", true, "run"};
    s.commands = {run, {{"pretrain", "export", dir(s.key, "run"), "--out", dir(s.key, "encoder.pt")}}};
    if (!settings.contains("holdout") || (settings["holdout"].is_number() && settings["holdout"].get<double>() > 0))
      s.commands.push_back({{"pretrain", "eval", dir(s.key, "run"), "--out", dir(s.key, "retrieval.json")}});
    return add(std::move(s));
  }

  // `train`: the step whose train/ the detector trains on (the people step, or a budget of it);
  // val/ is always the people step's.
  std::string finetune_step(const json& settings, int seed, const std::string& train,
                            const std::map<std::string, std::string>& init, const std::string& label,
                            const std::string& where) {
    const std::string& people = plan_.people;
    Step s;
    s.kind = "finetune";
    json init_keys = json::object();
    for (const auto& [branch, key] : init) init_keys[branch] = key;
    s.config = {{"settings", settings}, {"seed", seed}, {"init", init_keys}};
    s.inputs = {{"data", train}};
    for (const auto& [branch, key] : init) s.inputs.push_back({init_flag(branch), key});
    s.label = label + ": finetune";
    s.work = work_of(settings);
    s.key = digest_key(s.kind, s.config, s.inputs);
    std::vector<std::string> args = {"finetune",        "--data",           dir(train, "train"),
                                     "--val",           dir(people, "val"), "--out",
                                     dir(s.key, "run"), "--seed",           std::to_string(seed)};
    for (const auto& [branch, key] : init) {
      args.push_back("--" + init_flag(branch));
      args.push_back(dir(key, "encoder.pt"));
    }
    if (contract_.finetune) contract_.finetune(settings, kOwnedFinetune, file_, where);
    const auto f = flags(settings, kOwnedFinetune, file_, where);
    args.insert(args.end(), f.begin(), f.end());
    s.commands = {{args, "", true, "run"}};
    return add(std::move(s));
  }

  std::string eval_step(const json& settings, const std::string& finetune, const std::string& people,
                        const std::string& label) {
    Step s;
    s.kind = "eval";
    s.config = {{"settings", settings}};
    s.inputs = {{"finetune", finetune}, {"people", people}};
    s.label = label + ": eval";
    s.key = digest_key(s.kind, s.config, s.inputs);
    std::vector<std::string> args = {"eval",
                                     "--model",
                                     dir(finetune, "run"),
                                     "--data",
                                     dir(people, "split.json"),
                                     "--split",
                                     "test",
                                     "--out",
                                     dir(s.key, "metrics.json"),
                                     "--results",
                                     dir(s.key, "results.json"),
                                     "--pr-plot",
                                     dir(s.key, "pr.png")};
    const auto f = flags(settings, kOwnedEval, file_, "eval");
    args.insert(args.end(), f.begin(), f.end());
    s.commands = {{args, "", true, ""}};
    return add(std::move(s));
  }

 private:
  Plan& plan_;
  std::string file_;
  const StepContract& contract_;
  std::map<std::string, std::size_t> index_;
};

}  // namespace

const Step& Plan::step(const std::string& key) const {
  for (const auto& s : steps)
    if (s.key == key) return s;
  fail("plan: no step " + key);
}

void apply_override(json& study, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    fail("--set " + assignment + ": expected PATH=VALUE (e.g. pretrain.max-steps=2000)");
  try {
    // A string that is not UTF-8 would throw later, where the plan's keys are digested.
    (void)json(assignment).dump();
  } catch (const json::type_error&) {
    fail("--set: an assignment that is not UTF-8 (" + std::to_string(assignment.size()) + " bytes)");
  }
  const std::string path = assignment.substr(0, eq), text = assignment.substr(eq + 1);
  json value = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (value.is_discarded()) value = text;
  std::vector<std::string> parts;
  std::stringstream ss(path);
  for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
  json* at = &study;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const bool last = i + 1 == parts.size();
    const auto& p = parts[i];
    if (at->is_array()) {
      json* found = nullptr;
      for (auto& e : *at)
        if (e.is_object() && e.contains("name") && e["name"].is_string() && e["name"] == p) found = &e;
      if (!found) fail("--set " + assignment + ": no arm named '" + p + "'");
      if (last) fail("--set " + assignment + ": set a setting of the arm, not the arm");
      at = found;
      continue;
    }
    if (at->is_null()) *at = json::object();
    if (!at->is_object()) fail("--set " + assignment + ": '" + p + "' is inside a value, not a group of settings");
    if (last) {
      (*at)[p] = value;
      return;
    }
    if (!at->contains(p)) {
      // A group an arm leaves to the study's defaults ("pretrain": {} or absent) may be created.
      if (p != "pretrain" && p != "finetune" && p != "eval" && p != "seeds")
        fail("--set " + assignment + ": the study has no '" + p + "'");
      (*at)[p] = json::object();
    }
    at = &(*at)[p];
  }
}

namespace {

void check_study_fields(const json& study, const std::string& file) {
  if (!study.is_object()) bad(file, "study", "expected a JSON object");
  static const std::set<std::string> known = {"format",   "format_version", "name",  "description", "data", "pretrain",
                                              "finetune", "eval",           "seeds", "compare",     "arms", "budget"};
  for (const auto& [k, v] : study.items())
    if (!known.count(k))
      bad(file, k,
          "unknown field" + did_you_mean(nearest(k, std::vector<std::string>(known.begin(), known.end()))) +
              " (schemas/study.md lists them)");
  if (text_or(study, "format", "", file, "") != "timclr-study") bad(file, "format", "expected \"timclr-study\"");
  if (whole_or(study, "format_version", 0, file, "") != 1) bad(file, "format_version", "this timclr reads version 1");
  if (!study.contains("arms") || !study["arms"].is_array() || study["arms"].empty())
    bad(file, "arms", "expected a non-empty list of arms");
  const json& data = object_at(study, "data", file, "study");
  only_keys(data, {"pairs", "people"}, file, "data");
  only_keys(object_at(data, "pairs", file, "data"), {"synth", "index", "build"}, file, "data.pairs");
  only_keys(object_at(data, "people", file, "data"),
            {"synth", "split", "split-seed", "size", "train-images", "budget-seed"}, file, "data.people");
  only_keys(object_at(study, "seeds", file, "study"), {"pretrain", "finetune"}, file, "seeds");
  only_keys(object_at(study, "compare", file, "study"), {"baseline", "reference"}, file, "compare");
}

// What every arm starts from: the shared data steps, the study's step settings (checked where
// they are written; each arm's merged copy is checked again), its seeds and label budgets.
struct StudyDefaults {
  std::string pairs;  // the pairs step's key
  json pretrain, finetune, eval;
  std::vector<int> pretrain_seeds, finetune_seeds;
  std::vector<std::size_t> budgets;  // data.people.train-images
  std::uint64_t budget_seed = 0;     // one order of the train split for every budget
  int people_size = 128;
};

StudyDefaults study_defaults(const json& study, const std::string& file, Planner& planner, Plan& plan,
                             const StepContract& contract) {
  StudyDefaults d;
  const json& data = object_at(study, "data", file, "study");
  d.pairs = planner.pairs_step(object_at(data, "pairs", file, "data"));
  plan.people = planner.people_step(object_at(data, "people", file, "data"));
  d.pretrain = object_at(study, "pretrain", file, "study");
  d.finetune = object_at(study, "finetune", file, "study");
  d.eval = object_at(study, "eval", file, "study");
  const json& seeds = object_at(study, "seeds", file, "study");
  d.pretrain_seeds = seeds_at(seeds, "pretrain", {0}, file, "seeds");
  d.finetune_seeds = seeds_at(seeds, "finetune", {0}, file, "seeds");
  flags(d.pretrain, kOwnedPretrain, file, "pretrain");
  flags(d.finetune, kOwnedFinetune, file, "finetune");
  if (contract.pretrain_defaults) contract.pretrain_defaults(d.pretrain, kOwnedPretrain, file, "pretrain");
  if (contract.finetune) contract.finetune(d.finetune, kOwnedFinetune, file, "finetune");
  flags(d.eval, kOwnedEval, file, "eval");
  const json& people_data = object_at(data, "people", file, "data");
  d.budgets = budgets_at(people_data, file, "data.people");
  d.budget_seed = static_cast<std::uint64_t>(whole_or(people_data, "budget-seed", 0, file, "data.people"));
  d.people_size = whole_or(people_data, "size", 128, file, "data.people");
  return d;
}

// An arm's pretraining: none (null or absent), one encoder for every branch ("all"), or one per
// branch, each the study's settings merged with the arm's.
std::map<std::string, json> arm_encoders(const json& arm, const json& pretrain, const std::string& file,
                                         const std::string& where) {
  std::map<std::string, json> encoders;
  if (!arm.contains("pretrain") || arm["pretrain"].is_null()) return encoders;
  const json& pt = arm["pretrain"];
  if (!pt.is_object()) bad(file, where + ".pretrain", "expected null, settings, or {\"branches\": {...}}");
  if (!pt.contains("branches")) {
    encoders["all"] = merged(pretrain, pt);
    return encoders;
  }
  if (pt.size() != 1 || !pt["branches"].is_object() || pt["branches"].empty())
    bad(file, where + ".pretrain.branches", "expected {\"rgb\": {...}, \"depth\": {...}} and nothing beside it");
  for (const auto& [branch, settings] : pt["branches"].items()) {
    if (branch != "rgb" && branch != "depth" && branch != "fusion")
      bad(file, where + ".pretrain.branches." + branch, "branches are rgb, depth and fusion");
    if (!settings.is_object()) bad(file, where + ".pretrain.branches." + branch, "expected settings");
    encoders[branch] = merged(pretrain, settings);
  }
  return encoders;
}

// The name and label of arm `a`, checked: present, free of the characters that mark budgets and
// paths, not taken by another arm (`names`), and no unknown field beside them.
Arm arm_header(const json& arm, const std::string& where, const std::string& file, std::set<std::string>& names) {
  if (!arm.is_object() || !arm.contains("name") || !arm["name"].is_string() || arm["name"].get<std::string>().empty())
    bad(file, where, "an arm needs a \"name\"");
  Arm out;
  out.name = arm["name"].get<std::string>();
  if (out.name.find_first_of(". /@") != std::string::npos)
    bad(file, where + ".name", "no '.', '/', '@' or space in a name ('@' marks a budget: timclr@16)");
  if (!names.insert(out.name).second) bad(file, where + ".name", "arm '" + out.name + "' appears twice");
  out.label = text_or(arm, "label", out.name, file, where);
  for (const auto& [k, v] : arm.items())
    if (!kArmFields.count(k))
      bad(file, where + "." + k,
          "unknown field of an arm" +
              did_you_mean(nearest(k, std::vector<std::string>(kArmFields.begin(), kArmFields.end()))));
  for (const char* key : {"baseline", "reference"})
    if (arm.contains(key) && !arm[key].is_string())
      bad(file, where + "." + key, "expected the name of the arm this one is compared with");
  out.baseline = text_or(arm, "baseline", "", file, where);
  out.reference = text_or(arm, "reference", "", file, where);
  return out;
}

// Arm `a` of the study as plan arms: one per label budget ("name@16"), or one on the whole
// train split, each with a run per (pretraining seed, finetuning seed).
void plan_arm(const json& arm, const Arm& head, const std::string& where, const std::string& file,
              const StudyDefaults& d, Planner& planner, Plan& plan) {
  const auto arm_budgets = arm.contains("train-images") ? budgets_at(arm, file, where) : d.budgets;
  const json& arm_seeds = object_at(arm, "seeds", file, where);
  const auto ps = seeds_at(arm_seeds, "pretrain", d.pretrain_seeds, file, where + ".seeds");
  const auto fs_ = seeds_at(arm_seeds, "finetune", d.finetune_seeds, file, where + ".seeds");
  const json ft = merged(d.finetune, object_at(arm, "finetune", file, where));
  const json ev = merged(d.eval, object_at(arm, "eval", file, where));
  const auto encoders = arm_encoders(arm, d.pretrain, file, where);
  const std::vector<std::size_t> variants = arm_budgets.empty() ? std::vector<std::size_t>{0} : arm_budgets;
  for (const std::size_t budget : variants) {
    Arm v = head;
    v.base = head.name;
    v.budget = budget;
    v.budgeted = !arm_budgets.empty();
    v.name = v.budgeted ? head.name + "@" + (budget ? std::to_string(budget) : "all") : head.name;
    v.label = v.budgeted ? head.label + ", " + (budget ? std::to_string(budget) : "all") + " images" : head.label;
    const std::string train = budget ? planner.budget_step(budget, d.budget_seed, d.people_size) : plan.people;
    for (int p : ps)
      for (int f : fs_) {
        const std::string label = v.name + " p" + std::to_string(p) + " f" + std::to_string(f);
        std::map<std::string, std::string> init;
        for (const auto& [branch, settings] : encoders)
          init[branch] = planner.pretrain_step(
              settings, p, d.pairs, head.name + " p" + std::to_string(p) + (branch == "all" ? "" : " " + branch),
              where + ".pretrain");
        // Without pretraining, the pretraining seed still makes a distinct detector.
        const int seed = encoders.empty() ? kSeeds * p + f : f;
        const auto tuned = planner.finetune_step(ft, seed, train, init, label, where + ".finetune");
        v.runs.push_back({p, f, planner.eval_step(ev, tuned, plan.people, label)});
      }
    plan.arms.push_back(std::move(v));
  }
}

// The study's baseline and reference (compare), every arm's own, checked against the arms'
// names; then each arm is compared with the other arm at its own budget: an arm at a budget of
// N images with the other's N-image variant, an arm on the whole train split (no budgets, or
// "all") with the other's whole-split variant; none ("") where the other lacks that budget.
void resolve_comparisons(Plan& plan, const json& study, const std::set<std::string>& names, const std::string& file) {
  const json& compare = object_at(study, "compare", file, "study");
  plan.baseline = text_or(compare, "baseline", plan.arms.front().base, file, "compare");
  plan.reference = text_or(compare, "reference", plan.arms.back().base, file, "compare");
  for (const auto* which : {&plan.baseline, &plan.reference})
    if (!names.count(*which)) bad(file, "compare", "'" + *which + "' is not an arm");
  for (const auto& arm : plan.arms)
    for (const auto* other : {&arm.baseline, &arm.reference})
      if (!other->empty() && !names.count(*other))
        bad(file, "arms." + arm.base + (other == &arm.baseline ? ".baseline" : ".reference"),
            "'" + *other + "' is not an arm");
  const auto at_budget = [&](const std::string& base, std::size_t budget) {
    for (const auto& other : plan.arms)
      if (other.base == base && (other.budgeted ? other.budget == budget : budget == 0)) return other.name;
    return std::string();
  };
  for (auto& arm : plan.arms) {
    arm.baseline = at_budget(arm.baseline.empty() ? plan.baseline : arm.baseline, arm.budget);
    arm.reference = at_budget(arm.reference.empty() ? plan.reference : arm.reference, arm.budget);
  }
}

}  // namespace

Plan make_plan(const json& study, const fs::path& root, const std::string& file, const fs::path& store,
               const StepContract& contract) {
  check_study_fields(study, file);
  Plan plan;
  plan.study = study;
  plan.root = root;
  plan.store = store.empty() ? root / "steps" : store;
  Planner planner(plan, file, contract);
  const StudyDefaults defaults = study_defaults(study, file, planner, plan, contract);
  std::set<std::string> names;
  for (std::size_t a = 0; a < study["arms"].size(); ++a) {
    const json& arm = study["arms"][a];
    const std::string where = "arms[" + std::to_string(a) + "]";
    const Arm head = arm_header(arm, where, file, names);
    plan_arm(arm, head, where, file, defaults, planner, plan);
  }
  resolve_comparisons(plan, study, names, file);
  return plan;
}

Plan load_plan(const fs::path& file, const std::vector<std::string>& overrides, const fs::path& root,
               const fs::path& store, const StepContract& contract) {
  if (fs::is_directory(file))
    fail(file.string() + ": is a folder; expected a study file (e.g. studies/table2-small.json)");
  json study = read_json(file, 16u << 20, "a study file");
  for (const auto& o : overrides) apply_override(study, o);
  return make_plan(study, root, file.string(), store.empty() ? store : fs::absolute(store), contract);
}

void to_json(json& j, const StepInput& in) { j = {{"name", in.name}, {"step", in.key}}; }

const std::string& Step::input(const std::string& name) const {
  for (const auto& in : inputs)
    if (in.name == name) return in.key;
  throw std::logic_error("study plan: step " + key + " has no input named '" + name + "'");
}

std::vector<std::string> Step::inputs_named(const std::string& prefix) const {
  std::vector<std::string> keys;
  for (const auto& in : inputs)
    if (in.name.rfind(prefix, 0) == 0) keys.push_back(in.key);
  return keys;
}

namespace {

// plan.json's inputs: [{"name", "step"}], or the bare keys of a plan written before names.
std::vector<StepInput> inputs_of(const json& listed, const std::string& kind) {
  std::vector<StepInput> out;
  for (std::size_t k = 0; k < listed.size(); ++k) {
    const auto& in = listed.at(k);
    if (in.is_string())
      out.push_back({positional_input_name(kind, k), in.get<std::string>()});
    else
      out.push_back({in.at("name").get<std::string>(), in.at("step").get<std::string>()});
  }
  return out;
}

}  // namespace

json plan_json(const Plan& plan) {
  json steps = json::array();
  for (const auto& s : plan.steps) {
    json commands = json::array();
    for (const auto& c : s.commands) commands.push_back(c.args);
    steps.push_back({{"key", s.key},
                     {"kind", s.kind},
                     {"label", s.label},
                     {"inputs", s.inputs},
                     {"config", s.config},
                     {"work", s.work},
                     {"commands", commands}});
  }
  json arms = json::array();
  for (const auto& a : plan.arms) {
    json runs = json::array();
    for (const auto& r : a.runs)
      runs.push_back({{"pretrain_seed", r.pretrain_seed}, {"finetune_seed", r.finetune_seed}, {"eval", r.eval}});
    arms.push_back({{"name", a.name},
                    {"label", a.label},
                    {"runs", runs},
                    {"base", a.base},
                    {"budget", a.budget},
                    {"budgeted", a.budgeted},
                    {"baseline", a.baseline},
                    {"reference", a.reference}});
  }
  return {{"format", "timclr-study-plan"},
          {"format_version", 1},
          {"study", plan.study},
          {"baseline", plan.baseline},
          {"reference", plan.reference},
          {"people", plan.people},
          {"store", plan.store.string()},
          {"arms", arms},
          {"steps", steps}};
}

Plan read_plan(const fs::path& root) {
  const auto file = root / "plan.json";
  if (!fs::exists(file))
    fail(root.string() + ": no plan.json (not a study folder: `timclr study run STUDY.json --out " + root.string() +
         "` makes one)");
  const json j = read_json(file);
  // plan.json is this program's own file; one edited or damaged by hand is named, not a crash.
  try {
    if (!tag_is(j, "format", "timclr-study-plan")) fail(file.string() + ": not a study plan");
    Plan plan;
    plan.root = root;
    plan.study = j.at("study");
    plan.baseline = j.at("baseline");
    plan.reference = j.at("reference");
    plan.people = j.at("people");
    plan.store = j.value("store", (root / "steps").string());
    for (const auto& s : j.at("steps")) {
      Step step;
      step.key = s.at("key");
      step.kind = s.at("kind");
      step.label = s.at("label");
      step.inputs = inputs_of(s.at("inputs"), step.kind);
      step.config = s.at("config");
      step.work = s.at("work");
      plan.steps.push_back(std::move(step));
    }
    for (const auto& a : j.at("arms")) {
      Arm arm;
      arm.name = a.at("name");
      arm.label = a.at("label");
      for (const auto& r : a.at("runs"))
        arm.runs.push_back({r.at("pretrain_seed"), r.at("finetune_seed"), r.at("eval")});
      // Plans written before budgets: every arm on the whole split, compared with the study's arms.
      arm.base = a.value("base", arm.name);
      arm.budget = a.value("budget", std::size_t{0});
      arm.budgeted = a.value("budgeted", false);
      arm.baseline = a.value("baseline", plan.baseline);
      arm.reference = a.value("reference", plan.reference);
      plan.arms.push_back(std::move(arm));
    }
    return plan;
  } catch (const json::exception& e) {
    fail(file.string() + ": not a plan this timclr wrote (" + e.what() + ")");
  }
}

}  // namespace timclr::study
