#include "liblearn/study/study_report.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>

#include "libdata/annotations/dataset.hpp"
#include "libdata/annotations/operations/operations.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/progress.hpp"
#include "libdata/core/random.hpp"
#include "libdata/eval/coco_evaluator.hpp"
#include "libdata/eval/coco_results.hpp"
#include "liblearn/finetune/run_files.hpp"
#include "liblearn/study/report_charts.hpp"
#include "liblearn/study/statistics.hpp"

namespace timclr::study {

namespace {

using nlohmann::json;
constexpr std::size_t kMinSubsetImages = 10;
const std::set<std::string> kBoxFactors = {"occlusion", "pose", "aid", "truncation", "occluder"};

struct RunScores {
  std::size_t arm = 0;
  const ArmRun* run = nullptr;
  std::vector<eval::CocoDetection> detections;
  std::vector<std::vector<std::size_t>> by_image;  // detection indices per test image index
};

json spread_json(const std::vector<double>& v) {
  const Spread s = spread(v);
  return {{"n", s.n}, {"mean", s.mean}, {"std", s.std}};
}

// Test images of each factor subset ("light=low", "occlusion=heavy"), by image id.
std::map<std::string, std::vector<std::int64_t>> factor_subsets(const annotations::Dataset& test) {
  std::map<std::string, std::set<std::int64_t>> sets;
  for (const auto& im : test.images)
    for (const auto& [key, value] : im.factors)
      if (std::holds_alternative<std::string>(value)) sets[key + "=" + std::get<std::string>(value)].insert(im.id);
  for (const auto& a : test.annotations)
    for (const auto& [key, value] : a.factors)
      if (kBoxFactors.count(key) && std::holds_alternative<std::string>(value))
        sets[key + "=" + std::get<std::string>(value)].insert(a.image_id);
  std::map<std::string, std::vector<std::int64_t>> out;
  for (const auto& [name, ids] : sets)
    if (ids.size() >= kMinSubsetImages) out[name] = std::vector<std::int64_t>(ids.begin(), ids.end());
  return out;
}

// A bootstrap replicate: the ground truth of the drawn images, renumbered 1..I, and each run's
// detections on them.
struct Replicate {
  eval::CocoGroundTruthSet gt;
  std::vector<std::size_t> drawn;
};

Replicate draw(const eval::CocoGroundTruthSet& gt, const std::vector<std::vector<std::size_t>>& gt_by_image,
               std::uint64_t seed, std::uint64_t replicate) {
  Replicate r;
  KeyedRandom random(hash_keys(seed, 0xb0075, replicate));
  const std::size_t images = gt.image_ids.size();
  r.gt.categories = gt.categories;
  std::int64_t next_id = 1;
  for (std::size_t j = 0; j < images; ++j) {
    const std::size_t i = static_cast<std::size_t>(random.modulo(images));
    r.drawn.push_back(i);
    r.gt.image_ids.push_back(static_cast<std::int64_t>(j + 1));
    for (std::size_t a : gt_by_image[i]) {
      eval::CocoGroundTruth g = gt.annotations[a];
      g.id = next_id++;
      g.image_id = static_cast<std::int64_t>(j + 1);
      r.gt.annotations.push_back(g);
    }
  }
  return r;
}

std::array<double, 2> score(const eval::CocoEvaluator& evaluator, const RunScores& run,
                            const std::vector<std::size_t>& drawn) {
  std::vector<eval::CocoDetection> dets;
  for (std::size_t j = 0; j < drawn.size(); ++j)
    for (std::size_t d : run.by_image[drawn[j]]) {
      eval::CocoDetection copy = run.detections[d];
      copy.image_id = static_cast<std::int64_t>(j + 1);
      dets.push_back(copy);
    }
  const auto m = evaluator.evaluate(dets);
  return {m.stats[eval::AP], m.stats[eval::AP50]};
}

double seconds_of(const Plan& plan, const std::string& key) {
  const auto file = plan.folder(key) / "done.json";
  return fs::exists(file) ? read_json(file).value("seconds", 0.0) : 0.0;
}

// ---- scoring ------------------------------------------------------------------------------

// The test split, as the scores index it.
struct TestSet {
  fs::path split_file;
  eval::CocoGroundTruthSet gt;
  std::map<std::int64_t, std::size_t> image_index;    // image id -> index into gt.image_ids
  std::vector<std::vector<std::size_t>> gt_by_image;  // annotation indices per image index
  std::map<std::string, std::vector<std::int64_t>> subsets;
  std::size_t train_images = 0;
};

TestSet load_test_set(const Plan& plan) {
  TestSet t;
  t.split_file = plan.folder(plan.people) / "split.json";
  if (!fs::exists(t.split_file)) fail(plan.root.string() + ": no run has finished yet (the test split is not made)");
  const auto split = annotations::read_dataset(t.split_file);
  const auto test = annotations::select(split, "test", "");
  t.train_images = annotations::select(split, "train", "").images.size();
  t.gt = eval::coco_ground_truth(test);
  for (std::size_t i = 0; i < t.gt.image_ids.size(); ++i) t.image_index[t.gt.image_ids[i]] = i;
  t.gt_by_image.resize(t.gt.image_ids.size());
  for (std::size_t a = 0; a < t.gt.annotations.size(); ++a)
    t.gt_by_image[t.image_index.at(t.gt.annotations[a].image_id)].push_back(a);
  t.subsets = factor_subsets(test);
  return t;
}

// Every finished run's detections, indexed by test image.
std::vector<RunScores> finished_runs(const Plan& plan, const TestSet& t) {
  std::vector<RunScores> runs;
  for (std::size_t a = 0; a < plan.arms.size(); ++a)
    for (const auto& r : plan.arms[a].runs) {
      const auto folder = plan.folder(r.eval);
      if (!fs::exists(folder / "done.json")) continue;
      RunScores s;
      s.arm = a;
      s.run = &r;
      s.detections = eval::read_coco_results(folder / "results.json");
      s.by_image.resize(t.gt.image_ids.size());
      for (std::size_t d = 0; d < s.detections.size(); ++d) {
        const auto it = t.image_index.find(s.detections[d].image_id);
        if (it == t.image_index.end())
          fail((folder / "results.json").string() + ": [" + std::to_string(d) + "]: image_id " +
               std::to_string(s.detections[d].image_id) + " is not a test image of " + t.split_file.string());
        s.by_image[it->second].push_back(d);
      }
      runs.push_back(std::move(s));
    }
  if (runs.empty()) fail(plan.root.string() + ": no run of the study has finished yet");
  return runs;
}

// Every finished run scored (AP, AP50) on the whole test set, on each factor subset and on each
// bootstrap replicate (every run on the same draws), with what the intervals group runs by.
struct Scored {
  std::vector<RunScores> runs;
  std::vector<std::array<double, 2>> whole;
  std::vector<std::map<std::string, std::array<double, 2>>> by_subset;
  std::vector<std::vector<std::array<double, 2>>> boot;  // [replicate][run]
  std::vector<std::vector<std::size_t>> runs_of;         // run indices per arm
  // Per run: its group for the hierarchical bootstrap (its pretraining seed; one group for an arm
  // without pretraining, whose runs differ by their finetune seed alone) and the seed its
  // finetune ran with (runs of two arms with the same one share data order and head init).
  std::vector<int> group, finetune_seed;
};

Scored score_runs(const Plan& plan, const TestSet& t, std::vector<RunScores> runs, const ReportOptions& options) {
  Scored s;
  s.runs = std::move(runs);
  const std::size_t n = s.runs.size();
  const eval::CocoEvaluator evaluator(t.gt);
  s.whole.resize(n);
  s.by_subset.resize(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    const auto m = evaluator.evaluate(s.runs[i].detections);
    s.whole[i] = {m.stats[eval::AP], m.stats[eval::AP50]};
    for (const auto& [name, ids] : t.subsets) {
      const auto sub = evaluator.evaluate(s.runs[i].detections, ids);
      s.by_subset[i][name] = {sub.stats[eval::AP], sub.stats[eval::AP50]};
    }
  });
  const auto replicates = static_cast<std::size_t>(options.bootstrap);
  s.boot.assign(replicates, std::vector<std::array<double, 2>>(n));
  tbb::parallel_for(std::size_t(0), replicates, [&](std::size_t b) {
    const Replicate rep = draw(t.gt, t.gt_by_image, options.seed, b);
    const eval::CocoEvaluator e(rep.gt);
    for (std::size_t i = 0; i < n; ++i) s.boot[b][i] = score(e, s.runs[i], rep.drawn);
  });
  s.runs_of.resize(plan.arms.size());
  s.group.resize(n);
  s.finetune_seed.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    s.runs_of[s.runs[i].arm].push_back(i);
    const auto& ft = plan.step(plan.step(s.runs[i].run->eval).input("finetune"));
    s.group[i] = !ft.inputs_named("init").empty() ? s.runs[i].run->pretrain_seed : 0;
    s.finetune_seed[i] = ft.config.value("seed", s.runs[i].run->finetune_seed);
  }
  return s;
}

// ---- an arm's scores ----------------------------------------------------------------------

// Val AP against the optimiser step (finetune --val-every): val.jsonl, one record a score.
json val_curve_of(const fs::path& file) {
  json curve = json::array();
  if (!fs::exists(file)) return curve;
  std::istringstream lines(read_file(file));
  std::string line;
  while (std::getline(lines, line)) {
    if (line.empty()) continue;
    const auto j = json::parse(line, nullptr, false);
    if (j.is_object() && j.contains("step") && j.contains("AP")) curve.push_back({j["step"], j["AP"]});
  }
  return curve;
}

json run_entry(const Plan& plan, const ArmRun& run, const std::array<double, 2>& whole) {
  json r = {{"pretrain_seed", run.pretrain_seed},
            {"finetune_seed", run.finetune_seed},
            {"AP", whole[0]},
            {"AP50", whole[1]},
            {"eval", run.eval}};
  const auto finetune_run = plan.folder(plan.step(run.eval).input("finetune")) / "run";
  const auto val_file = finetune_run / learn::kValMetricsFile;
  if (fs::exists(val_file)) r["val_AP"] = read_json(val_file).at("stats").at("AP");
  const json curve = val_curve_of(finetune_run / "val.jsonl");
  if (curve.size() > 1) r["val_curve"] = curve;
  return r;
}

// The arm's val curve: mean and std over its runs at each step all of them scored (null when
// fewer than two steps have that).
json mean_val_curve(const json& run_list) {
  std::map<std::int64_t, std::vector<double>> at_step;
  std::size_t curves = 0;
  for (const auto& r : run_list)
    if (r.contains("val_curve")) {
      ++curves;
      for (const auto& p : r["val_curve"]) at_step[p[0].get<std::int64_t>()].push_back(p[1].get<double>());
    }
  json curve = json::array();
  for (const auto& [step, values] : at_step)
    if (values.size() == curves) {
      const Spread sp = spread(values);
      curve.push_back({{"step", step}, {"mean", sp.mean}, {"std", sp.std}});
    }
  return curves > 0 && curve.size() > 1 ? curve : json();
}

json factor_scores(const Scored& s, const TestSet& t, std::size_t arm) {
  json factors = json::object();
  for (const auto& [name, ids] : t.subsets) {
    std::vector<double> ap, ap50;
    for (std::size_t i : s.runs_of[arm]) {
      ap.push_back(s.by_subset[i].at(name)[0]);
      ap50.push_back(s.by_subset[i].at(name)[1]);
    }
    factors[name] = {{"images", ids.size()}, {"AP", spread_json(ap)}, {"AP50", spread_json(ap50)}};
  }
  return factors;
}

// The encoders' pair retrieval on held-out videos (pretrain eval), per encoder of the arm.
json retrieval_of(const Plan& plan, const Arm& arm) {
  json retrieval = json::array();
  std::set<std::string> seen;
  for (const auto& r : arm.runs) {
    const auto& ft = plan.step(plan.step(r.eval).input("finetune"));
    for (const auto& encoder : ft.inputs_named("init")) {
      const auto file = plan.folder(encoder) / "retrieval.json";
      if (!seen.insert(encoder).second || !fs::exists(file)) continue;
      json j = read_json(file);
      j["encoder"] = encoder;
      j["label"] = plan.step(encoder).label;
      retrieval.push_back(j);
    }
  }
  return retrieval;
}

// ---- intervals ------------------------------------------------------------------------------

// The values `value(i)` of an arm's runs, with each run's bootstrap group.
template <typename Value>
std::pair<std::vector<double>, std::vector<int>> values_of(const Scored& s, std::size_t arm, Value&& value) {
  std::vector<double> v;
  std::vector<int> g;
  for (std::size_t i : s.runs_of[arm]) {
    v.push_back(value(i));
    g.push_back(s.group[i]);
  }
  return {v, g};
}

// The hierarchical bootstrap interval of the difference of arm `a`'s and arm `o`'s means of
// `stat` (pretraining seeds, then finetune seeds within them, then test images: statistics.hpp),
// and the images-only interval the reports gave before (seeds held fixed, so it leaves seed
// variance out).
void add_intervals(json& d, const Scored& s, std::size_t a, std::size_t o, int stat, std::uint64_t seed) {
  const std::size_t replicates = s.boot.size();
  if (replicates == 0) return;
  std::vector<double> hierarchical, images_only;
  std::size_t above = 0;
  for (std::size_t b = 0; b < replicates; ++b) {
    const auto [ba, gba] = values_of(s, a, [&](std::size_t i) { return s.boot[b][i][stat]; });
    const auto [bo, gbo] = values_of(s, o, [&](std::size_t i) { return s.boot[b][i][stat]; });
    const double h = hierarchical_mean(ba, gba, hash_keys(seed, 0x41e7a, b, a)) -
                     hierarchical_mean(bo, gbo, hash_keys(seed, 0x41e7a, b, o));
    hierarchical.push_back(h);
    images_only.push_back(grouped_mean(ba, gba) - grouped_mean(bo, gbo));
    above += h > 0;
  }
  d["ci95"] = {quantile(hierarchical, 0.025), quantile(hierarchical, 0.975)};
  d["fraction_above_0"] = static_cast<double>(above) / static_cast<double>(replicates);
  d["ci95_images_only"] = {quantile(images_only, 0.025), quantile(images_only, 0.975)};
}

// Runs of the two arms that finetuned with the same seed (and pretraining seed label): their
// differences of `stat`, or null when no run pairs.
json paired_seeds(const Scored& s, std::size_t a, std::size_t o, int stat) {
  std::vector<double> paired;
  json pairs = json::array();
  for (std::size_t i : s.runs_of[a])
    for (std::size_t j : s.runs_of[o])
      if (s.finetune_seed[i] == s.finetune_seed[j] && s.runs[i].run->pretrain_seed == s.runs[j].run->pretrain_seed) {
        paired.push_back(s.whole[i][stat] - s.whole[j][stat]);
        pairs.push_back({{"pretrain_seed", s.runs[i].run->pretrain_seed},
                         {"finetune_seed", s.finetune_seed[i]},
                         {"difference", paired.back()}});
      }
  if (paired.empty()) return json();
  const Spread sp = spread(paired);
  return {{"pairs", pairs},
          {"n", sp.n},
          {"mean", sp.mean},
          {"std", sp.std},
          {"above_0", std::count_if(paired.begin(), paired.end(), [](double v) { return v > 0; })}};
}

// Arm `a` against arm `o` (its baseline or reference): per statistic, the point difference of
// the arms' means, the intervals and the paired per-seed differences.
json difference(const Plan& plan, const Scored& s, std::size_t a, std::size_t o, std::uint64_t seed) {
  json diff = json::object();
  for (int stat = 0; stat < 2; ++stat) {
    const auto [va, ga] = values_of(s, a, [&](std::size_t i) { return s.whole[i][stat]; });
    const auto [vo, go] = values_of(s, o, [&](std::size_t i) { return s.whole[i][stat]; });
    json d = {{"difference", grouped_mean(va, ga) - grouped_mean(vo, go)}};
    add_intervals(d, s, a, o, stat, seed);
    if (json paired = paired_seeds(s, a, o, stat); !paired.is_null()) d["paired_seeds"] = paired;
    diff[stat == 0 ? "AP" : "AP50"] = d;
  }
  diff["arm"] = plan.arms[o].name;
  diff["arm_base"] = plan.arms[o].base;
  return diff;
}

json arm_entry(const Plan& plan, const Scored& s, const TestSet& t, std::size_t a,
               const std::map<std::string, std::size_t>& arm_index, std::uint64_t seed) {
  const Arm& arm = plan.arms[a];
  json entry = {{"name", arm.name},
                {"label", arm.label},
                {"base", arm.base},
                {"budget", arm.budget},
                {"budgeted", arm.budgeted},
                {"runs_planned", arm.runs.size()},
                {"runs_done", s.runs_of[a].size()}};
  std::vector<double> ap, ap50;
  json run_list = json::array();
  for (std::size_t i : s.runs_of[a]) {
    ap.push_back(s.whole[i][0]);
    ap50.push_back(s.whole[i][1]);
    run_list.push_back(run_entry(plan, *s.runs[i].run, s.whole[i]));
  }
  entry["runs"] = run_list;
  if (json curve = mean_val_curve(run_list); !curve.is_null()) entry["val_curve"] = curve;
  if (!ap.empty()) {
    entry["AP"] = spread_json(ap);
    entry["AP50"] = spread_json(ap50);
    entry["factors"] = factor_scores(s, t, a);
    std::set<int> pretraining_seeds;
    for (std::size_t i : s.runs_of[a]) pretraining_seeds.insert(s.group[i]);
    entry["pretraining_seeds_resampled"] = pretraining_seeds.size();
  }
  if (json retrieval = retrieval_of(plan, arm); !retrieval.empty()) entry["retrieval"] = retrieval;
  for (const bool to_baseline : {true, false}) {
    const auto it = arm_index.find(to_baseline ? arm.baseline : arm.reference);
    if (it == arm_index.end()) continue;
    const std::size_t o = it->second;
    if (a == o || s.runs_of[a].empty() || s.runs_of[o].empty()) continue;
    entry[to_baseline ? "vs_baseline" : "vs_reference"] = difference(plan, s, a, o, seed);
  }
  return entry;
}

// ---- tests and timings --------------------------------------------------------------------

// Rank tests over the arms' per-run AP (Kruskal-Wallis, then Dunn with Bonferroni), into
// `report` when at least two arms have runs.
void add_rank_tests(json& report, const Plan& plan, const Scored& s) {
  std::vector<std::vector<double>> groups;
  std::vector<std::string> names;
  for (std::size_t a = 0; a < plan.arms.size(); ++a) {
    if (s.runs_of[a].empty()) continue;
    std::vector<double> g;
    for (std::size_t i : s.runs_of[a]) g.push_back(s.whole[i][0]);
    groups.push_back(g);
    names.push_back(plan.arms[a].name);
  }
  if (groups.size() < 2) return;
  const auto kw = kruskal_wallis(groups);
  json dunn = json::array();
  for (const auto& d : dunn_bonferroni(groups))
    dunn.push_back({{"a", names[d.a]}, {"b", names[d.b]}, {"z", d.z}, {"p", d.p}, {"p_bonferroni", d.p_bonferroni}});
  report["kruskal_wallis"] = {{"H", kw.h}, {"dof", kw.dof}, {"p", kw.p}, {"runs", kw.n}, {"over", "per-run AP"}};
  report["dunn"] = dunn;
}

// Wall time (kept apart from the scores: a resumed study has the same scores, not the same times).
json timings_of(const Plan& plan) {
  json timings = {{"by_kind", json::object()}, {"by_arm", json::object()}};
  for (const auto& s : plan.steps) {
    const double t = seconds_of(plan, s.key);
    timings["by_kind"][s.kind] = timings["by_kind"].value(s.kind, 0.0) + t;
  }
  for (const auto& arm : plan.arms) {
    std::set<std::string> keys;
    for (const auto& r : arm.runs) {
      keys.insert(r.eval);
      const auto& ft = plan.step(plan.step(r.eval).input("finetune"));
      keys.insert(ft.key);
      for (const auto& encoder : ft.inputs_named("init")) keys.insert(encoder);
    }
    double t = 0;
    for (const auto& k : keys) t += seconds_of(plan, k);
    timings["by_arm"][arm.name] = t;
  }
  return timings;
}

}  // namespace

json make_report(const Plan& plan, const ReportOptions& options) {
  if (options.bootstrap < 0) fail("--bootstrap must be at least 0");
  const TestSet test = load_test_set(plan);
  const Scored scored = score_runs(plan, test, finished_runs(plan, test), options);
  json report = {{"format", "timclr-study-report"},
                 {"format_version", 1},
                 {"study", plan.study.value("name", std::string())},
                 {"test_images", test.gt.image_ids.size()},
                 {"test_boxes", test.gt.annotations.size()},
                 {"train_images", test.train_images},
                 {"bootstrap",
                  {{"replicates", scored.boot.size()},
                   {"seed", options.seed},
                   {"intervals",
                    "hierarchical: pretraining seeds, then finetune seeds within them, then test images; "
                    "ci95_images_only: test images alone, seeds fixed"}}},
                 {"baseline", plan.baseline},
                 {"reference", plan.reference}};
  std::map<std::string, std::size_t> arm_index;
  for (std::size_t a = 0; a < plan.arms.size(); ++a) arm_index[plan.arms[a].name] = a;
  json arms = json::array();
  for (std::size_t a = 0; a < plan.arms.size(); ++a)
    arms.push_back(arm_entry(plan, scored, test, a, arm_index, options.seed));
  report["arms"] = arms;
  add_rank_tests(report, plan, scored);
  report["timings"] = timings_of(plan);
  return report;
}

namespace {

std::string num(double v, int digits = 3) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(digits) << v;
  return o.str();
}

std::string pm(const json& s) {
  if (s.is_null()) return "–";
  return num(s.at("mean").get<double>()) + " ± " + num(s.at("std").get<double>());
}

// A number that older files may not have: "–" where absent.
std::string opt(const json& j, const char* key) { return j.contains(key) ? num(j[key].get<double>()) : "–"; }

std::string p_text(double p) {
  if (p < 0.001) return "< 0.001";
  return num(p, 3);
}

}  // namespace

namespace {

// The title and how to read the numbers.
void md_intro(std::ostream& md, const json& report) {
  md << "# Study report: " << report.value("study", std::string()) << "\n\n"
     << "Test split: " << report.at("test_images") << " images, " << report.at("test_boxes")
     << " boxes. AP is COCO AP@[.50:.95] (pycocotools' rules), AP50 at IoU 0.5; mean ± std over each arm's runs "
     << "(sample std). Intervals: 95 % bootstrap (" << report["bootstrap"]["replicates"]
     << " replicates); ΔAP is the difference of the arms' means over pretraining seeds (the AP columns' difference "
        "once every run of both is done), and its interval is hierarchical: each replicate draws the arms' pretraining "
        "seeds, then their finetune seeds "
        "within "
        "those, then the test images (shared by every arm), so the intervals hold seed variance as well as test-set "
        "variance (liblearn/study/statistics.hpp). An arm with one pretraining seed has no pretraining-seed spread to "
        "draw from: its interval holds finetune-seed and image variance only. The images-only intervals of earlier "
        "reports (seeds held fixed) are in the table after this one.\n\n";
}

// One row per arm: runs, AP, AP50, ΔAP against the baseline and the reference, val AP.
void md_arms(std::ostream& md, const json& report) {
  const std::string baseline = report.at("baseline"), reference = report.at("reference");
  md << "## Arms\n\n| arm | runs | AP | AP50 | ΔAP vs " << baseline << " [95 % CI] | ΔAP vs " << reference
     << " [95 % CI] | val AP |\n|---|---|---|---|---|---|---|\n";
  auto ci = [&](const json& arm, const char* key) -> std::string {
    if (!arm.contains(key)) return "–";
    const auto& d = arm[key]["AP"];
    std::string out = (d["difference"].get<double>() >= 0 ? "+" : "") + num(d["difference"].get<double>());
    if (d.contains("ci95"))
      out += " [" + num(d["ci95"][0].get<double>()) + ", " + num(d["ci95"][1].get<double>()) + "]";
    // An arm compared with another arm than the column's (its own baseline or reference) says so.
    const std::string column = key == std::string("vs_baseline") ? baseline : reference;
    if (arm[key].value("arm_base", column) != column) out += " (vs " + arm[key]["arm"].get<std::string>() + ")";
    return out;
  };
  for (const auto& arm : report.at("arms")) {
    std::vector<double> val;
    for (const auto& r : arm.at("runs"))
      if (r.contains("val_AP")) val.push_back(r["val_AP"].get<double>());
    const Spread v = spread(val);
    md << "| " << arm.at("label").get<std::string>() << " | " << arm.at("runs_done") << "/" << arm.at("runs_planned")
       << " | " << pm(arm.value("AP", json())) << " | " << pm(arm.value("AP50", json())) << " | "
       << ci(arm, "vs_baseline") << " | " << ci(arm, "vs_reference") << " | "
       << (v.n ? num(v.mean) + " ± " + num(v.std) : "–") << " |\n";
  }
}

// The intervals side by side, and the paired per-seed differences.
void md_intervals(std::ostream& md, const json& report) {
  const std::string baseline = report.at("baseline"), reference = report.at("reference");
  for (const char* key : {"vs_baseline", "vs_reference"}) {
    const std::string other = key == std::string("vs_baseline") ? baseline : reference;
    md << "\n## ΔAP vs " << other << ": intervals and paired seeds\n\n"
       << "Paired seeds: the runs of both arms that finetuned with the same seed, their AP differences as mean ± std "
          "and how many are above 0.\n\n| arm | pretraining seeds | ΔAP | hierarchical 95 % | images only 95 % | "
          "P(Δ > 0) | paired seeds |\n|---|---|---|---|---|---|---|\n";
    for (const auto& arm : report.at("arms")) {
      if (!arm.contains(key)) continue;
      const auto& d = arm[key]["AP"];
      const auto interval = [&](const char* name) {
        return d.contains(name) ? "[" + num(d[name][0].get<double>()) + ", " + num(d[name][1].get<double>()) + "]"
                                : std::string("–");
      };
      std::string paired = "–";
      if (d.contains("paired_seeds")) {
        const auto& p = d["paired_seeds"];
        paired = std::to_string(p["n"].get<int>()) + ": " + num(p["mean"].get<double>()) + " ± " +
                 num(p["std"].get<double>()) + ", " + std::to_string(p["above_0"].get<int>()) + " above 0";
      }
      const std::string against = arm[key].value("arm", other);
      md << "| " << arm.at("label").get<std::string>() << (against != other ? " (vs " + against + ")" : "") << " | "
         << arm.value("pretraining_seeds_resampled", 0) << " | " << num(d["difference"].get<double>()) << " | "
         << interval("ci95") << " | " << interval("ci95_images_only") << " | "
         << (d.contains("fraction_above_0") ? num(d["fraction_above_0"].get<double>()) : "–") << " | " << paired
         << " |\n";
    }
  }
}

// Label budgets: ΔAP against the baseline at each budget (in images, "all" last).
void md_budgets(std::ostream& md, const json& report) {
  const std::string baseline = report.at("baseline"), reference = report.at("reference");
  std::vector<std::size_t> budgets;
  for (const auto& arm : report.at("arms")) {
    const auto b = arm.value("budget", std::size_t{0});
    if (arm.value("budgeted", false) && std::find(budgets.begin(), budgets.end(), b) == budgets.end())
      budgets.push_back(b);
  }
  std::sort(budgets.begin(), budgets.end(), [](std::size_t a, std::size_t b) { return (a - 1) < (b - 1); });
  if (!budgets.empty()) {
    md << "\n## ΔAP against the baseline per label budget (hierarchical 95 % interval)\n\nEach budget is the first N "
          "images of one fixed order of the train split (budgets nest; every arm trains on the same N).\n\n| arm |";
    for (auto b : budgets)
      md << " " << (b ? std::to_string(b) : "all " + report.value("train_images", json()).dump()) << " images |";
    md << "\n|---|";
    for (std::size_t i = 0; i < budgets.size(); ++i) md << "---|";
    md << "\n";
    std::vector<std::string> bases;
    for (const auto& arm : report.at("arms")) {
      const std::string base = arm.value("base", arm.at("name").get<std::string>());
      if (std::find(bases.begin(), bases.end(), base) == bases.end()) bases.push_back(base);
    }
    for (const auto& base : bases) {
      std::string row = "| " + base + " |";
      bool any = false;
      for (auto b : budgets) {
        std::string cell = " – |";
        for (const auto& arm : report.at("arms"))
          // Only differences to the study's baseline share this table (a probe's own baseline
          // is in the tables above).
          if (arm.value("base", std::string()) == base && arm.value("budgeted", false) &&
              arm.value("budget", std::size_t{0}) == b && arm.contains("vs_baseline") &&
              arm["vs_baseline"].value("arm_base", baseline) == baseline) {
            const auto& d = arm["vs_baseline"]["AP"];
            cell = " " + num(d["difference"].get<double>()) +
                   (d.contains("ci95")
                        ? " [" + num(d["ci95"][0].get<double>()) + ", " + num(d["ci95"][1].get<double>()) + "]"
                        : "") +
                   " |";
            any = true;
          }
        row += cell;
      }
      if (any) md << row << "\n";
    }
    md << "\nChart: `budgets.png` (ΔAP against budget per arm, with the intervals).\n";
  }
}

// Factor table: rows are subsets, columns arms.
void md_factors(std::ostream& md, const json& report) {
  std::set<std::string> subsets;
  for (const auto& arm : report.at("arms"))
    if (arm.contains("factors"))
      for (const auto& [name, _] : arm["factors"].items()) subsets.insert(name);
  if (!subsets.empty()) {
    md << "\n## AP per factor (mean ± std over runs)\n\nAn image counts under a box-level factor (occlusion, pose, "
          "aid, truncation, occluder) when any of its boxes has that value.\n\n| subset (images) |";
    for (const auto& arm : report.at("arms")) md << " " << arm.at("name").get<std::string>() << " |";
    md << "\n|---|";
    for (std::size_t i = 0; i < report.at("arms").size(); ++i) md << "---|";
    md << "\n";
    for (const auto& name : subsets) {
      std::string images;
      for (const auto& arm : report.at("arms"))
        if (arm.contains("factors") && arm["factors"].contains(name))
          images = std::to_string(arm["factors"][name]["images"].get<int>());
      md << "| " << name << " (" << images << ") |";
      for (const auto& arm : report.at("arms")) {
        if (arm.contains("factors") && arm["factors"].contains(name))
          md << " " << pm(arm["factors"][name]["AP"]) << " |";
        else
          md << " – |";
      }
      md << "\n";
    }
  }
}

// Kruskal-Wallis and Dunn's pairs with the baseline or the reference.
void md_rank_tests(std::ostream& md, const json& report) {
  const std::string baseline = report.at("baseline"), reference = report.at("reference");
  if (report.contains("kruskal_wallis")) {
    const auto& kw = report["kruskal_wallis"];
    md << "\n## Rank tests (per-run AP)\n\nKruskal–Wallis across " << kw["dof"].get<int>() + 1 << " arms, "
       << kw["runs"] << " runs: H = " << num(kw["H"].get<double>()) << ", p = " << p_text(kw["p"].get<double>())
       << ".\n\nDunn's tests with Bonferroni's correction, pairs with " << reference << " or " << baseline
       << ":\n\n| pair | z | p | p (Bonferroni) |\n|---|---|---|---|\n";
    for (const auto& d : report.at("dunn")) {
      const std::string a = d["a"], b = d["b"];
      if (a != reference && b != reference && a != baseline && b != baseline) continue;
      md << "| " << a << " – " << b << " | " << num(d["z"].get<double>(), 2) << " | " << p_text(d["p"].get<double>())
         << " | " << p_text(d["p_bonferroni"].get<double>()) << " |\n";
    }
    md << "\nWith few runs per arm the rank tests have little power: read them beside the bootstrap intervals.\n";
  }
}

// The encoders' pair retrieval beside the matchers that learned nothing.
void md_retrieval(std::ostream& md, const json& report) {
  bool any_retrieval = false;
  for (const auto& arm : report.at("arms")) any_retrieval = any_retrieval || arm.contains("retrieval");
  if (any_retrieval) {
    md << "\n## Encoders: pair retrieval on held-out videos (pretrain eval)\n\nBeside each encoder, on the same "
          "pairs: the same network at its initialisation (random), and two matchers that learned nothing: 8x8 "
          "thumbnails by L2 and colour / depth histograms by intersection (eval/retrieval.hpp). An encoder below them "
          "has learned less about these pairs than their pixels tell.\n\n| encoder | representation | top-1 | "
          "top-5 | random top-1 | thumbnail top-1 | histogram top-1 |\n|---|---|---|---|---|---|---|\n";
    std::set<std::string> seen;
    for (const auto& arm : report.at("arms"))
      if (arm.contains("retrieval"))
        for (const auto& r : arm["retrieval"]) {
          if (!seen.insert(r["encoder"].get<std::string>()).second) continue;
          for (const auto& s : r["scores"])
            md << "| " << r["label"].get<std::string>() << " | " << s.value("representation", std::string()) << " | "
               << num(s.value("top1", 0.0)) << " | " << num(s.value("top5", 0.0)) << " | "
               << num(s.value("random_top1", 0.0)) << " | " << opt(s, "thumbnail_top1") << " | "
               << opt(s, "histogram_top1") << " |\n";
        }
  }
}

// Wall time per arm and per step kind.
void md_timings(std::ostream& md, const json& report) {
  if (report.contains("timings")) {
    md << "\n## Wall time\n\n| arm | time (its encoders, detectors and evals) |\n|---|---|\n";
    for (const auto& [arm, t] : report["timings"]["by_arm"].items())
      md << "| " << arm << " | " << clock_text(t) << " |\n";
    md << "\n| step kind | total |\n|---|---|\n";
    double total = 0;
    for (const auto& [kind, t] : report["timings"]["by_kind"].items()) {
      md << "| " << kind << " | " << clock_text(t) << " |\n";
      total += t.get<double>();
    }
    md << "| all steps | " << clock_text(total) << " |\n";
  }
}

// The charts written beside the report.
void md_charts(std::ostream& md, const json& report) {
  bool curves = false;
  for (const auto& arm : report.at("arms")) curves = curves || arm.contains("val_curve");
  md << "\nCharts: `ap.png` (AP per arm, mean ± std, each run a dot), `factors.png` (mean AP per factor subset and "
        "arm)"
     << (curves ? ", `val.png` (val AP against the finetune step, mean over each arm's runs: whether an init only "
                  "speeds convergence)"
                : "")
     << ".\n";
}

}  // namespace

std::string report_markdown(const json& report) {
  std::ostringstream md;
  using Section = void (*)(std::ostream&, const json&);
  for (const Section section :
       {md_intro, md_arms, md_intervals, md_budgets, md_factors, md_rank_tests, md_retrieval, md_timings, md_charts})
    section(md, report);
  return md.str();
}

json write_report(const Plan& plan, const ReportOptions& options, std::ostream& out) {
  const json report = make_report(plan, options);
  write_json_atomic(plan.root / "report.json", report);
  const std::string md = report_markdown(report);
  write_file_atomic(plan.root / "report.md", md);
  write_png_atomic(plan.root / "ap.png", draw_arm_chart(report));
  write_png_atomic(plan.root / "factors.png", draw_factor_map(report));
  bool curves = false, budgets = false;
  for (const auto& arm : report.at("arms")) {
    curves = curves || arm.contains("val_curve");
    budgets = budgets || arm.value("budgeted", false);
  }
  if (curves) write_png_atomic(plan.root / "val.png", draw_val_curves(report));
  if (budgets) write_png_atomic(plan.root / "budgets.png", draw_budget_chart(report));
  out << md.substr(0, md.find("\n## AP per factor")) << "\n";
  return report;
}

}  // namespace timclr::study
