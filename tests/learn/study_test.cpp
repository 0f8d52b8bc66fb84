// The study runner's pieces: rank tests against scipy's documented values, overrides, plan
// keys (shared steps once, a change reaches exactly its dependants) and the study files of
// studies/ planning without error.
#include <gtest/gtest.h>

#include <sstream>

#include <cmath>
#include <functional>
#include <set>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "liblearn/study/report_charts.hpp"
#include "liblearn/study/statistics.hpp"
#include "liblearn/study/step_contract.hpp"
#include "liblearn/study/study_plan.hpp"
#include "support/test_support.hpp"

namespace timclr::study {
namespace {

using nlohmann::json;

TEST(StudyStatistics, KruskalWallisMatchesScipysDocumentedValues) {
  // scipy.stats.kruskal's docstring: kruskal([1,3,5,7,9], [2,4,6,8,10]) = (0.2727272727272734,
  // 0.6015081344405895); with ties, kruskal([1,1,1], [2,2,2], [2,2]) = (7.0, 0.0301973834223185).
  const auto a = kruskal_wallis({{1, 3, 5, 7, 9}, {2, 4, 6, 8, 10}});
  EXPECT_NEAR(a.h, 0.2727272727272734, 1e-12);
  EXPECT_NEAR(a.p, 0.6015081344405895, 1e-12);
  EXPECT_EQ(a.dof, 1);
  const auto b = kruskal_wallis({{1, 1, 1}, {2, 2, 2}, {2, 2}});
  EXPECT_NEAR(b.h, 7.0, 1e-12);
  EXPECT_NEAR(b.p, 0.0301973834223185, 1e-12);
  const auto tied = kruskal_wallis({{1, 1}, {1, 1}});
  EXPECT_EQ(tied.h, 0);
  EXPECT_EQ(tied.p, 1);
  EXPECT_THROW(kruskal_wallis({{1, 2}}), DataError);
  EXPECT_THROW(kruskal_wallis({{1, 2}, {}}), DataError);
}

TEST(StudyStatistics, DunnOfTwoGroupsIsKruskalWallis) {
  // With two groups Dunn's z^2 equals the tie-corrected H and its two-sided p equals H's
  // chi-square(1) p: two formulas that agree only when both are right.
  for (const auto& groups : std::vector<std::vector<std::vector<double>>>{
           {{1, 3, 5, 7, 9}, {2, 4, 6, 8, 10}}, {{0.2, 0.3, 0.3, 0.5}, {0.3, 0.6, 0.7}}, {{1, 1, 2}, {2, 3, 3, 3}}}) {
    const auto kw = kruskal_wallis(groups);
    const auto dunn = dunn_bonferroni(groups);
    ASSERT_EQ(dunn.size(), 1u);
    EXPECT_NEAR(dunn[0].z * dunn[0].z, kw.h, 1e-9);
    EXPECT_NEAR(dunn[0].p, kw.p, 1e-9);
    EXPECT_EQ(dunn[0].p_bonferroni, dunn[0].p);
  }
  const auto three = dunn_bonferroni({{1, 2, 3}, {4, 5, 6}, {7, 8, 9}});
  ASSERT_EQ(three.size(), 3u);
  EXPECT_LT(three[1].z, 0);  // group 0 ranks below group 2
  for (const auto& d : three) EXPECT_NEAR(d.p_bonferroni, std::min(1.0, 3 * d.p), 1e-15);
}

TEST(StudyStatistics, SpreadQuantileAndRanks) {
  const auto s = spread({1, 2, 3, 4});
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_NEAR(s.std, std::sqrt(5.0 / 3.0), 1e-15);
  EXPECT_EQ(spread({7}).std, 0);
  EXPECT_DOUBLE_EQ(quantile({4, 1, 3, 2}, 0.5), 2.5);  // numpy.quantile([1,2,3,4], 0.5)
  EXPECT_DOUBLE_EQ(quantile({1, 2, 3, 4, 5}, 0.975), 4.9);
  EXPECT_EQ(average_ranks({10, 20, 10, 30}), (std::vector<double>{1.5, 3, 1.5, 4}));
}

json tiny_study() { return read_json(fs::path(TIMCLR_SOURCE_DIR) / "tests/data/study/tiny.json"); }

std::set<std::string> keys(const Plan& p) {
  std::set<std::string> out;
  for (const auto& s : p.steps) out.insert(s.key);
  return out;
}

TEST(StudyPlan, SharedStepsOnceAndChangesReachTheirDependants) {
  const Plan plan = make_plan(tiny_study(), "/tmp/s");
  // 1 pair cache + 1 people set + 1 encoder (one pretraining seed) + 6 detectors + 6 evals.
  EXPECT_EQ(plan.steps.size(), 15u);
  std::map<std::string, int> kinds;
  for (const auto& s : plan.steps) ++kinds[s.kind];
  EXPECT_EQ(kinds["pretrain"], 1);
  EXPECT_EQ(kinds["finetune"], 6);
  // Inputs come first.
  std::set<std::string> seen;
  for (const auto& s : plan.steps) {
    for (const auto& in : s.inputs)
      EXPECT_TRUE(seen.count(in.key)) << s.key << " reads " << in.name << " " << in.key << " before it is made";
    seen.insert(s.key);
  }
  // The same study plans to the same keys; a finetune setting changes finetune and eval keys only.
  EXPECT_EQ(keys(make_plan(tiny_study(), "/elsewhere")), keys(plan));
  json changed = tiny_study();
  apply_override(changed, "finetune.max-steps=5");
  const auto after = keys(make_plan(changed, "/tmp/s"));
  for (const auto& s : plan.steps)
    EXPECT_EQ(after.count(s.key) == 1, s.kind != "finetune" && s.kind != "eval") << s.key;
  // An arm's own setting changes that arm's steps only.
  json arm = tiny_study();
  apply_override(arm, "arms.timclr.pretrain.lr=0.002");
  const Plan p2 = make_plan(arm, "/tmp/s");
  std::size_t differ = 0;
  for (const auto& s : p2.steps) differ += !keys(plan).count(s.key);
  EXPECT_EQ(differ, 1u + 2u + 2u);  // its encoder, its two detectors and their evals
  // Seeds: the scratch arm's runs are distinct detectors.
  EXPECT_EQ(plan.arms[0].runs.size(), 2u);
  EXPECT_NE(plan.arms[0].runs[0].eval, plan.arms[0].runs[1].eval);
}

// Label budgets: every arm at every budget ("timclr@4"), one budget step per budget shared by the
// arms, whose shards take the first N images of one order (labels shards --images, nested);
// each arm is compared with the baseline at its own budget; an arm's own "train-images" and
// "baseline" override the study's; the plan keeps it all through plan.json.
TEST(StudyPlan, LabelBudgetsExpandTheArmsAndCompareAtTheSameBudget) {
  json study = tiny_study();
  study["data"]["people"]["train-images"] = json::array({4, 8});
  study["arms"].push_back({{"name", "probe"},
                           {"pretrain", {{"learner", "timclr"}}},
                           {"finetune", {{"freeze", "encoder"}}},
                           {"train-images", 8},
                           {"baseline", "rgb"}});
  study["arms"].push_back({{"name", "whole"}, {"pretrain", nullptr}, {"train-images", "all"}});
  const Plan plan = make_plan(study, "/tmp/s");
  std::vector<std::string> names;
  for (const auto& a : plan.arms) names.push_back(a.name);
  EXPECT_EQ(names, (std::vector<std::string>{"scratch@4", "scratch@8", "rgb@4", "rgb@8", "timclr@4", "timclr@8",
                                             "probe@8", "whole@all"}));
  std::map<std::string, const Step*> budget;
  for (const auto& s : plan.steps)
    if (s.kind == "budget") budget[s.config.at("train-images").dump()] = &s;
  ASSERT_EQ(budget.size(), 2u);
  const auto& cmd = budget.at("4")->commands.at(0).args;
  EXPECT_NE(std::find(cmd.begin(), cmd.end(), "--images"), cmd.end());
  ASSERT_EQ(budget.at("4")->inputs.size(), 1u);
  EXPECT_EQ(budget.at("4")->input("people"), plan.people);
  // The whole train split: the people step's shards; no baseline at that budget, so none.
  const Arm& whole = plan.arms.back();
  EXPECT_EQ(plan.step(plan.step(whole.runs.at(0).eval).input("finetune")).input("data"), plan.people);
  EXPECT_EQ(whole.baseline, "");
  for (const auto& a : plan.arms) {
    if (a.base == "whole") continue;
    const std::string b = std::to_string(a.budget);
    EXPECT_EQ(a.baseline, (a.base == "probe" ? "rgb@" : "scratch@") + b) << a.name;
    EXPECT_EQ(a.reference, "timclr@" + b) << a.name;
    // Its detectors train on its budget's shards and validate on the whole val split.
    const auto& ft = plan.step(plan.step(a.runs.at(0).eval).input("finetune"));
    EXPECT_EQ(ft.input("data"), budget.at(b)->key) << a.name;
    const auto& args = ft.commands.at(0).args;
    const auto data = std::find(args.begin(), args.end(), "--data");
    ASSERT_NE(data, args.end());
    EXPECT_EQ(*(data + 1), (plan.folder(budget.at(b)->key) / "train").string());
  }
  // The probe trains frozen, its pretraining is the timclr arm's (one encoder for both).
  EXPECT_EQ(plan.step(plan.step(plan.arms[6].runs[0].eval).input("finetune")).input("init"),
            plan.step(plan.step(plan.arms[4].runs[0].eval).input("finetune")).input("init"));
  EXPECT_THROW(plan.step(plan.arms[6].runs[0].eval).input("init"), std::logic_error) << "an eval step has no encoder";
  // Through plan.json and back.
  const auto root = fs::temp_directory_path() / "timclr-study-budget-plan";
  fs::create_directories(root);
  Plan written = plan;
  written.root = root;
  write_json_atomic(root / "plan.json", plan_json(written));
  const Plan read = read_plan(root);
  ASSERT_EQ(read.steps.size(), plan.steps.size());
  for (std::size_t k = 0; k < plan.steps.size(); ++k) {
    ASSERT_EQ(read.steps[k].inputs.size(), plan.steps[k].inputs.size());
    for (std::size_t i = 0; i < plan.steps[k].inputs.size(); ++i) {
      EXPECT_EQ(read.steps[k].inputs[i].name, plan.steps[k].inputs[i].name);
      EXPECT_EQ(read.steps[k].inputs[i].key, plan.steps[k].inputs[i].key);
    }
  }
  // A plan.json written before inputs had names lists their keys alone: the names come from
  // their places.
  json old = plan_json(written);
  for (auto& step : old["steps"]) {
    json keys = json::array();
    for (const auto& in : step["inputs"]) keys.push_back(in["step"]);
    step["inputs"] = keys;
  }
  write_json_atomic(root / "plan.json", old);
  const Plan before = read_plan(root);
  const auto& old_eval = before.step(before.arms[6].runs[0].eval);
  EXPECT_EQ(old_eval.input("finetune"), plan.step(plan.arms[6].runs[0].eval).input("finetune"));
  EXPECT_EQ(before.step(old_eval.input("finetune")).inputs_named("init").size(), 1u);
  ASSERT_EQ(read.arms.size(), plan.arms.size());
  EXPECT_EQ(read.arms[6].budget, 8u);
  EXPECT_EQ(read.arms[6].baseline, "rgb@8");
  EXPECT_TRUE(read.arms.back().budgeted);
  fs::remove_all(root);
  // Mistakes are named.
  json bad = tiny_study();
  bad["data"]["people"]["train-images"] = json::array({4, 0});
  EXPECT_NE(test::data_error_of([&] { make_plan(bad, "/tmp/s", "t.json"); }).find("data.people.train-images"),
            std::string::npos);
  bad = tiny_study();
  bad["arms"][0]["baseline"] = "nobody";
  EXPECT_NE(test::data_error_of([&] { make_plan(bad, "/tmp/s", "t.json"); }).find("'nobody' is not an arm"),
            std::string::npos);
  bad = tiny_study();
  bad["arms"][0]["name"] = "a@4";
  EXPECT_NE(test::data_error_of([&] { make_plan(bad, "/tmp/s", "t.json"); }).find("'@'"), std::string::npos);
}

TEST(StudyPlan, OverridesAndMistakesAreNamed) {
  json s = tiny_study();
  apply_override(s, "seeds.finetune=[0,1,2]");
  EXPECT_EQ(s["seeds"]["finetune"].size(), 3u);
  apply_override(s, "arms.rgb.label=RGB only");
  EXPECT_EQ(s["arms"][1]["label"], "RGB only");
  apply_override(s, "pretrain.optimizer=lars");
  EXPECT_EQ(s["pretrain"]["optimizer"], "lars");
  auto message = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const DataError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([&] { apply_override(s, "arms.nosuch.pretrain.lr=1"); }).find("no arm named 'nosuch'"),
            std::string::npos);
  EXPECT_NE(message([&] { apply_override(s, "nothere.x=1"); }).find("no 'nothere'"), std::string::npos);
  EXPECT_NE(message([&] { apply_override(s, "pretrain"); }).find("PATH=VALUE"), std::string::npos);
  // Found by fuzzing (corpus/fuzz_study/finding-override-*): an arm whose name is not a string,
  // and an assignment that is not UTF-8, escaped as nlohmann exceptions; both are refused.
  json odd = tiny_study();
  odd["arms"][0]["name"] = {{"e", ""}};
  EXPECT_NE(message([&] { apply_override(odd, "arms.r=3"); }).find("no arm named 'r'"), std::string::npos);
  EXPECT_NE(message([&] { apply_override(s, "finetune.lr=\xff"); }).find("not UTF-8"), std::string::npos);
  json owned = tiny_study();
  owned["finetune"]["out"] = "x";
  EXPECT_NE(
      message([&] { make_plan(owned, "/tmp/s", "t.json"); }).find("t.json: finetune.out: the study runner sets --out"),
      std::string::npos);
  json twice = tiny_study();
  twice["arms"][1]["name"] = "scratch";
  EXPECT_NE(message([&] { make_plan(twice, "/tmp/s", "t.json"); }).find("appears twice"), std::string::npos);
  json unknown = tiny_study();
  unknown["armz"] = json::array();
  EXPECT_NE(message([&] { make_plan(unknown, "/tmp/s", "t.json"); }).find("t.json: armz: unknown field"),
            std::string::npos);
  EXPECT_NE(message([&] { make_plan(unknown, "/tmp/s", "t.json"); }).find("(did you mean 'arms'?)"), std::string::npos);
  // Fields inside data, seeds and compare are checked too (an unknown one was ignored), with the
  // nearest name and the list.
  json nested = tiny_study();
  nested["data"]["pairs"]["cache"] = "x";
  auto said = message([&] { make_plan(nested, "/tmp/s", "t.json"); });
  EXPECT_NE(said.find("t.json: data.pairs.cache: unknown field"), std::string::npos) << said;
  EXPECT_NE(said.find("the fields are synth, index, build"), std::string::npos) << said;
  nested = tiny_study();
  nested["data"]["people"]["splitt"] = json::object();
  said = message([&] { make_plan(nested, "/tmp/s", "t.json"); });
  EXPECT_NE(said.find("data.people.splitt: unknown field (did you mean 'split'"), std::string::npos) << said;
  nested = tiny_study();
  nested["arms"][0]["finetun"] = json::object();
  said = message([&] { make_plan(nested, "/tmp/s", "t.json"); });
  EXPECT_NE(said.find("(did you mean 'finetune'?)"), std::string::npos) << said;
  json compare = tiny_study();
  compare["compare"]["reference"] = "moco";
  EXPECT_NE(message([&] { make_plan(compare, "/tmp/s", "t.json"); }).find("'moco' is not an arm"), std::string::npos);
  // Found by fuzzing (corpus/fuzz_study/finding-study-format-not-a-string.json): an optional
  // field of another type escaped as nlohmann's type_error; each is named.
  const std::vector<std::pair<std::string, json>> mistyped = {
      {"format", json::array()},           {"format_version", "1"},    {"arms.0.label", 3},
      {"arms.0.baseline", json::object()}, {"compare.reference", 1.5}, {"data.people.size", -2},
      {"data.people.split-seed", "x"}};
  for (const auto& [path, value] : mistyped) {
    json odd_type = tiny_study();
    json* at = &odd_type;
    std::stringstream parts(path);
    for (std::string p; std::getline(parts, p, '.');) at = at->is_array() ? &(*at)[std::stoul(p)] : &(*at)[p];
    *at = value;
    std::string dotted = path;
    if (dotted.rfind("arms.0.", 0) == 0) dotted = "arms[0]." + dotted.substr(7);
    said = message([&] { make_plan(odd_type, "/tmp/s", "t.json"); });
    EXPECT_NE(said.find("t.json: " + dotted + ": "), std::string::npos) << path << ": " << said;
  }
}

// The settings of a step are checked against its verb's own declarations when the study is
// planned (liblearn/study/step_contract.hpp): a typo or an out-of-range value fails at plan
// time, naming the file, the arm's field and the key, not when that step's job starts.
TEST(StudyPlan, AStepsSettingsAreCheckedAgainstItsVerbAtPlanTime) {
  // The declarations as the study gets them: printed by the built `timclr learn options`.
  const auto printed = test::run_timclr("learn options");
  ASSERT_EQ(printed.status, 0) << printed.output;
  const auto contract = job_contract(JobOptions::from_json(json::parse(printed.output), "timclr learn options"));
  const auto said = [&](json study) {
    try {
      make_plan(study, "/tmp/s", "t.json", {}, contract);
    } catch (const DataError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  json s = tiny_study();
  s["arms"][0]["finetune"] = {{"max-step", 10}};
  EXPECT_NO_THROW(make_plan(s, "/tmp/s", "t.json")) << "without the jobs' contract the plan checks its own fields only";
  auto m = said(s);
  EXPECT_NE(m.find("t.json: arms[0].finetune.max-step: timclr finetune has no option --max-step"), std::string::npos)
      << m;
  EXPECT_NE(m.find("did you mean '--max-steps'"), std::string::npos) << m;
  s = tiny_study();
  s["finetune"]["lr"] = -1;
  m = said(s);
  EXPECT_NE(m.find("t.json: finetune.lr: timclr finetune: --lr -1 is out of range"), std::string::npos) << m;
  s = tiny_study();
  s["finetune"]["freeze"] = "backbone";
  EXPECT_NE(said(s).find("--freeze backbone is out of range"), std::string::npos) << said(s);
  s = tiny_study();
  s["finetune"]["max-steps"] = "ten";
  EXPECT_NE(said(s).find("--max-steps wants a value like"), std::string::npos) << said(s);
  // Text that reads as the declared type is taken, as the verb's flag parser takes it.
  s = tiny_study();
  s["finetune"]["max-steps"] = "10";
  s["finetune"]["verify"] = "false";
  EXPECT_EQ(said(s), "no error");
  // Pretrain: the step's learner decides which learner options exist.
  s = tiny_study();
  s["arms"][2]["pretrain"]["lambda-offdiag"] = 0.005;
  m = said(s);
  EXPECT_NE(m.find("has no option --lambda-offdiag"), std::string::npos) << m;
  EXPECT_NE(m.find("--learner " + s["arms"][2]["pretrain"].value("learner", std::string("timclr"))), std::string::npos)
      << m;
  s = tiny_study();
  s["arms"][2]["pretrain"]["learner"] = "nosuch";
  EXPECT_NE(said(s).find("pretrain.learner"), std::string::npos) << said(s);
  // The study's own pretrain block may hold any learner's option (an arm picks the learner), but
  // not a key no learner has.
  s = tiny_study();
  s["pretrain"]["lambda-offdiag"] = 0.005;
  s["pretrain"]["tauu"] = 0.2;
  m = said(s);
  EXPECT_NE(m.find("t.json: pretrain.tauu: timclr pretrain has no option --tauu (did you mean '--tau'?)"),
            std::string::npos)
      << m;
}

// factors.png wraps its columns into blocks that keep a page's width (one 36-subset strip was
// 2764 x 190 px); every subset is still drawn.
TEST(StudyCharts, TheFactorMapWrapsIntoRowsThatFitAPage) {
  json report = {{"arms", json::array()}};
  for (int a = 0; a < 3; ++a) {
    json arm = {{"label", "arm " + std::to_string(a)}, {"factors", json::object()}};
    for (int f = 0; f < 36; ++f)
      arm["factors"]["factor:light=" + std::to_string(f)] = {{"AP", {{"mean", 0.1 + 0.01 * f + 0.001 * a}}}};
    report["arms"].push_back(arm);
  }
  const cv::Mat wide = draw_factor_map(report);
  EXPECT_LE(wide.cols, 1400);
  EXPECT_GE(wide.rows, 3 * (36 + 3 * 30));  // three blocks or more, each a header and three rows
  EXPECT_LT(static_cast<double>(wide.cols) / wide.rows, 3.0) << wide.cols << "x" << wide.rows;
  // A few subsets stay one block.
  json small = report;
  for (auto& arm : small["arms"]) {
    json kept = json::object();
    for (int f = 0; f < 3; ++f)
      kept["factor:light=" + std::to_string(f)] = arm["factors"]["factor:light=" + std::to_string(f)];
    arm["factors"] = kept;
  }
  const cv::Mat narrow = draw_factor_map(small);
  EXPECT_LT(narrow.rows, 44 + 36 + 3 * 30 + 14 + 21);
}

TEST(StudyPlan, TheRepositorysStudiesPlan) {
  const fs::path dir = fs::path(TIMCLR_SOURCE_DIR) / "studies";
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".json") continue;
    ++files;
    const Plan p = load_plan(e.path(), {}, "/tmp/s");
    EXPECT_GE(p.arms.size(), 2u) << e.path();
    for (const auto& arm : p.arms) EXPECT_GE(arm.runs.size(), 3u) << e.path() << " " << arm.name;
    // The plan survives its own file.
    const Plan back = [&] {
      const fs::path tmp = fs::temp_directory_path() / ("study-plan-" + std::to_string(::getpid()));
      fs::create_directories(tmp);
      write_json_atomic(tmp / "plan.json", plan_json(p));
      Plan r = read_plan(tmp);
      fs::remove_all(tmp);
      return r;
    }();
    EXPECT_EQ(back.steps.size(), p.steps.size());
    EXPECT_EQ(back.arms.size(), p.arms.size());
  }
  EXPECT_GE(files, 3);
}

}  // namespace
}  // namespace timclr::study
