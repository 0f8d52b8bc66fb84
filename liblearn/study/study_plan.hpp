#pragma once
// A study (schemas/study.md): arms of pretraining + finetuning configs, repeated over seeds,
// scored on one test split. make_plan expands it into steps, each the timclr commands that make
// one intermediate result, stored in STUDY_DIR/steps/<kind>-<key>/ where the key is a digest of
// everything the result depends on: the step's own settings and the keys of its inputs. Arms
// that share a step share its key (one pair cache for every arm, one encoder for every finetune
// seed), and a changed setting changes exactly the keys downstream of it.
//
// Steps, in the order they depend on each other:
//   pairs     synth ntu -> ntu index -> ntu register -> pairs build        (data.pairs)
//   people    synth people -> labels import/relabel/split -> labels shards  (data.people)
//   budget    labels shards --images N: the first N train images of one fixed order
//             (data.people.train-images; budgets of one order nest, the same for every arm)
//   pretrain  timclr pretrain -> pretrain export -> pretrain eval           (one encoder)
//   finetune  timclr finetune --init ... --val                              (one detector)
//   eval      timclr eval --split test, per factor, with the COCO results   (its scores)
#include <filesystem>
#include <functional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace timclr::study {

// One timclr invocation of a step. `args` follow the program name ("pretrain", "--out", ...).
struct StepCommand {
  StepCommand(std::vector<std::string> args_, std::string clears_ = {}, bool threads_ = false,  // NOLINT
              std::string resumable_ = {})
      : args(std::move(args_)), clears(std::move(clears_)), threads(threads_), resumable(std::move(resumable_)) {}
  std::vector<std::string> args;
  std::string clears;     // output (relative to the step folder) removed before a rerun; "" = none
  bool threads = false;   // takes --threads (the runner appends its per-job share)
  std::string resumable;  // a training run folder: rerun with --resume when it holds checkpoint.pt
};

// A step another step reads the outputs of, under the name it reads them by: a budget step's
// "people"; a pretrain step's "pairs"; a finetune step's "data" (the train images) and one
// encoder per initialised branch, named by its flag ("init", "init-rgb", "init-depth"); an
// eval step's "finetune" (the detector) and "people" (the test set).
struct StepInput {
  std::string name;
  std::string key;  // the step's key
};
// {"name": …, "step": …}, as plan.json and step.json list a step's inputs.
void to_json(nlohmann::json& j, const StepInput& in);

struct Step {
  std::string kind;               // pairs | people | budget | pretrain | finetune | eval
  std::string key;                // "<kind>-<12 hex digits>": the folder under steps/
  nlohmann::json config;          // what the key digests
  std::vector<StepInput> inputs;  // the key digests their keys, in this order
  std::string label;              // "timclr p0 f1: finetune" (the first arm that needs it)
  std::vector<StepCommand> commands;
  double work = 1;  // relative size among steps of its kind (optimiser steps), for the ETA

  // The key of the input named `name`; std::logic_error when the step has none (a bug of the
  // plan's, never the user's).
  const std::string& input(const std::string& name) const;
  // The keys of the inputs whose names start with `prefix`, in order ("init": the encoders).
  std::vector<std::string> inputs_named(const std::string& prefix) const;
};

// One seeded repetition of an arm: the eval step that scores it.
struct ArmRun {
  int pretrain_seed = 0, finetune_seed = 0;
  std::string eval;  // step key
};

struct Arm {
  std::string name, label;
  std::vector<ArmRun> runs;
  // With label budgets, one Arm per (study arm, budget): name "<base>@<budget>" ("<base>@all"
  // for the whole train split, budget 0). budgeted: the arm has budgets (else its name is base).
  std::string base;
  std::size_t budget = 0;
  bool budgeted = false;
  // The arms the report compares this one with: the study's baseline and reference (or the arm's
  // own "baseline" / "reference"), at the same budget where they have it.
  std::string baseline, reference;
};

struct Plan {
  nlohmann::json study;         // the study after --set overrides
  std::filesystem::path root;   // STUDY_DIR: plan.json and the report
  std::filesystem::path store;  // where the steps live: STUDY_DIR/steps, or a store studies share (--steps)
  std::vector<Step> steps;      // every input before the steps that read it
  std::vector<Arm> arms;
  std::string baseline, reference;  // arm names (study arms, before budgets) the report compares with
  std::string people;               // the people step (its split.json holds the test split)

  const Step& step(const std::string& key) const;
  std::filesystem::path folder(const std::string& key) const { return store / key; }
};

// Applies "a.b.c=VALUE" to a study: VALUE is read as JSON when it parses (2000, true, "x",
// [0,1]) and as a string otherwise. Inside "arms", a path element names an arm
// (arms.timclr.pretrain.lr=0.001). DataError naming the override when its path is not there
// (only the last element may be new).
void apply_override(nlohmann::json& study, const std::string& assignment);

// What the jobs a study runs accept: each check gets a step's settings (the flags it will pass
// its verb), the flags the study runner sets itself, the study file and the field, and throws
// DataError naming the key the verb would refuse. `pretrain` checks an arm's merged pretrain
// settings, `pretrain_defaults` the study's own pretrain block (any learner's options),
// `finetune` a finetune step's and the study's finetune block. An empty check checks nothing:
// the plan itself needs no job (and so no libtorch); study::job_contract()
// (liblearn/study/step_contract.hpp) checks against the jobs' own declarations, given as data.
struct StepContract {
  using Check = std::function<void(const nlohmann::json& settings, const std::set<std::string>& owned,
                                   const std::string& file, const std::string& where)>;
  Check pretrain, pretrain_defaults, finetune;
};

// Validates a study and expands it. DataError naming the study file and the field at fault:
// unknown top-level keys, arms without a name or with a repeated one, settings the runner owns
// (--out, --shards, --data, --init*, --seed, --threads), empty seed lists, a baseline or
// reference that is not an arm, a label budget that is not a positive whole number.
// `store` empty = root / "steps". Each pretrain and finetune step's settings go through `contract`.
Plan make_plan(const nlohmann::json& study, const std::filesystem::path& root, const std::string& file = "study",
               const std::filesystem::path& store = {}, const StepContract& contract = {});

// Reads a study file, applies the overrides in order, and plans it into `root`.
Plan load_plan(const std::filesystem::path& file, const std::vector<std::string>& overrides,
               const std::filesystem::path& root, const std::filesystem::path& store = {},
               const StepContract& contract = {});

// The plan as written to STUDY_DIR/plan.json (what `study report` reads).
nlohmann::json plan_json(const Plan& plan);
Plan read_plan(const std::filesystem::path& root);

}  // namespace timclr::study
