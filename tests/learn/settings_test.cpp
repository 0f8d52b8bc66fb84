// Settings declared once, by the struct that consumes them (libdata/core/options.hpp): each
// flag's default is its member's initialiser, the jobs apply the resolved value to that member,
// and two tools that take the same setting share one declaration.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "libdata/augment/view_params.hpp"
#include "libdata/batches/detection_augment.hpp"
#include "libdata/core/error.hpp"
#include "liblearn/backbones/rgbd_encoder.hpp"
#include "liblearn/detect/myolov4.hpp"
#include "liblearn/finetune/detector_run.hpp"
#include "liblearn/finetune/finetune_settings.hpp"
#include "liblearn/learners/learner.hpp"
#include "liblearn/pretrain/pretrain_job.hpp"
#include "liblearn/pretrain/pretrain_settings.hpp"
#include "liblearn/train/job_config.hpp"

namespace timclr::learn {
namespace {

const OptionDecl& find(const std::vector<OptionDecl>& decls, const std::string& name) {
  const auto it = std::find_if(decls.begin(), decls.end(), [&](const OptionDecl& d) { return d.name == name; });
  if (it == decls.end()) throw std::runtime_error("no --" + name);
  return *it;
}

bool same(const OptionDecl& a, const OptionDecl& b) {
  return a.name == b.name && a.value == b.value && a.help == b.help && a.range.describe() == b.range.describe();
}

TEST(Settings, DefaultsAreTheStructsMemberInitialisers) {
  EXPECT_EQ(find(pretrain_options(), "crop-min").value.get<double>(), augment::AugmentConfig{}.crop_min);
  EXPECT_EQ(find(pretrain_options(), "size").value.get<int>(), augment::AugmentConfig{}.size);
  EXPECT_EQ(find(finetune_options(), "mosaic").value.get<double>(), batches::DetectionAugmentConfig{}.mosaic);
  EXPECT_EQ(find(finetune_options(), "size").value.get<int>(), batches::DetectionAugmentConfig{}.size);
  EXPECT_EQ(find(finetune_options(), "fuse-at").value, block_name(DetectorConfig{}.fuse_at));
  EXPECT_EQ(find(find_learner("timclr").options, "fuse-at").value, block_name(EncoderConfig{}.fuse_at));
  // A detector built with defaults fits an encoder built with defaults.
  EXPECT_EQ(DetectorConfig{}.fuse_at, EncoderConfig{}.fuse_at);
}

TEST(Settings, OneDeclarationPerSettingAcrossTools) {
  // --fuse-at: every learner and the detector hold the same row (flag, default, help, range).
  const auto& detector = find(finetune_options(), "fuse-at");
  for (const auto& info : learners()) EXPECT_TRUE(same(find(info.options, "fuse-at"), detector)) << info.name;
  // --crop-min and --size: pretrain's rows are the view recipe's (shards preview adds the same).
  const auto view = declarations(augment::AugmentConfig::settings());
  EXPECT_TRUE(same(find(pretrain_options(), "crop-min"), find(view, "crop-min")));
  EXPECT_TRUE(same(find(pretrain_options(), "size"), find(view, "size")));
  const auto det = declarations(batches::DetectionAugmentConfig::settings());
  for (const auto* flag : {"mosaic", "flip", "scale", "translate", "hsv-h", "hsv-s", "hsv-v", "size"})
    EXPECT_TRUE(same(find(finetune_options(), flag), find(det, flag))) << flag;
}

// Every option of pretrain and finetune is a row of exactly one settings table (the job's own
// struct, the loop's, the augmentation's, the detector's), with that table's default: a default
// is written once, by the member it initialises. The one deliberate exception is named: finetune
// checkpoints every 50 steps where the loop's default is 100.
TEST(Settings, EveryJobOptionIsOneTablesRowWithItsDefault) {
  using Table = std::pair<std::string, std::vector<OptionDecl>>;
  const std::vector<Table> pretrain_tables = {{"PretrainSettings", declarations(PretrainSettings::settings())},
                                              {"AugmentConfig", declarations(augment::AugmentConfig::settings())},
                                              {"RunnerSettings", declarations(RunnerSettings::settings())}};
  const std::vector<Table> finetune_tables = {
      {"FinetuneSettings", declarations(FinetuneSettings::settings())},
      {"DetectionAugmentConfig", declarations(batches::DetectionAugmentConfig::settings())},
      {"DetectorConfig", detector_options()},
      {"RunnerSettings", declarations(RunnerSettings::settings())}};
  const std::map<std::string, nlohmann::json> overrides = {{"checkpoint-every", 50}};
  for (const auto& [job, options, tables, allowed] :
       {std::make_tuple("pretrain", pretrain_options(), pretrain_tables, std::map<std::string, nlohmann::json>{}),
        std::make_tuple("finetune", finetune_options(), finetune_tables, overrides)}) {
    std::size_t rows = 0;
    for (const auto& [name, decls] : tables) rows += decls.size();
    EXPECT_EQ(options.size(), rows) << job << ": an option outside the tables, or a row in two of them";
    for (const auto& o : options) {
      std::vector<std::string> owners;
      const OptionDecl* row = nullptr;
      for (const auto& [name, decls] : tables)
        for (const auto& d : decls)
          if (d.name == o.name) {
            owners.push_back(name);
            row = &d;
          }
      ASSERT_EQ(owners.size(), 1u) << job << " --" << o.name << " is declared by " << owners.size() << " tables";
      const auto it = allowed.find(o.name);
      EXPECT_EQ(o.value, it == allowed.end() ? row->value : it->second) << job << " --" << o.name;
      EXPECT_EQ(o.help, row->help) << job << " --" << o.name;
    }
  }
  // A resolved config reaches the structs in their own types.
  const auto c = resolve_declared(finetune_options(), {{"data", "d"}, {"out", "o"}, {"batch", 4}, {"freeze", "trunks"}},
                                  "timclr finetune", {});
  const auto f = FinetuneSettings::of(c);
  EXPECT_EQ(f.batch, 4);
  EXPECT_EQ(f.freeze, "trunks");
  EXPECT_EQ(f.accumulate(), 16);
  EXPECT_EQ(f.init_of("rgb"), "");
  EXPECT_EQ(RunnerSettings::of(c).checkpoint_every, 50);
  // A config.json written before a row existed keeps the row's default.
  EXPECT_EQ(RunnerSettings::of(nlohmann::json{{"seed", 3}}).channels_last, "auto");
  EXPECT_EQ(RunnerSettings::of(nlohmann::json{{"seed", 3}}).seed, 3u);
}

TEST(Settings, ResolvedValuesReachTheMembersInTheirOwnType) {
  const auto resolved =
      resolve_declared(pretrain_options(), {{"crop-min", 0.35}, {"size", 96}}, "timclr pretrain", {"learner-options"});
  auto augment = augment::AugmentConfig::for_mode("combined");
  apply_settings(augment, augment::AugmentConfig::settings(), resolved);
  EXPECT_EQ(augment.crop_min, 0.35);
  EXPECT_EQ(augment.size, 96);
  EXPECT_TRUE(augment.augment);  // what the mode set, untouched

  const auto opts = resolve_options(find_learner("timclr"), {{"fuse-at", "c5"}, {"width", 0.25}});
  const auto encoder = encoder_config(opts);
  EXPECT_EQ(encoder.fuse_at, Block::c5);
  EXPECT_EQ(encoder.width, 0.25);
  EXPECT_TRUE(encoder.zero_init_residual);

  nlohmann::json det = nlohmann::json::object();
  for (const auto& d : finetune_options()) det[d.name] = d.value;
  det["fuse-at"] = "c4";
  det["modality"] = "rgb";
  det["categories"] = nlohmann::json::array({"person"});
  det["anchors"] = "1,1,2,2,3,3,4,4,5,5,6,6";
  const auto detector = detector_config(det);
  EXPECT_EQ(detector.fuse_at, Block::c4);
  EXPECT_EQ(detector.modality, "rgb");
  batches::DetectionAugmentConfig da;
  det["mosaic"] = 0.25;
  apply_settings(da, batches::DetectionAugmentConfig::settings(), det);
  EXPECT_EQ(da.mosaic, 0.25);
}

TEST(Settings, APretrainRunAtItsDefaultsDrawsTheViewsACacheMaterialises) {
  // pairs build --views V stores view pair v as the online reader's epoch v (schemas/pair-shards.md),
  // with the mode's recipe: that is pretrain's recipe at its defaults (the crop was 0.08 there
  // and 0.2 in pretrain while each wrote its own default).
  nlohmann::json defaults = nlohmann::json::object();
  for (const auto& d : pretrain_options()) defaults[d.name] = d.value;
  auto trained = augment::AugmentConfig::for_mode(defaults["pairs"].get<std::string>());
  apply_settings(trained, augment::AugmentConfig::settings(), defaults);
  const auto stored = augment::AugmentConfig::for_mode(pairs::PairMode::kCombined);
  EXPECT_EQ(trained.crop_min, stored.crop_min);
  EXPECT_EQ(trained.size, stored.size);
  EXPECT_EQ(trained.augment, stored.augment);
}

TEST(Settings, AnEnumeratedSettingTakesOnlyItsNames) {
  const auto& row = find(find_learner("timclr").options, "fuse-at");
  for (const auto* bad : {"c1", "c2", "C3", "layer3"}) {
    try {
      typed_option(row, bad, "learner 'timclr'");
      ADD_FAILURE() << bad << " accepted";
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find("one of c3, c4, c5"), std::string::npos) << e.what();
    }
  }
  DetectorConfig programmatic;
  programmatic.fuse_at = Block::c2;
  programmatic.anchors.assign(6, {1.0f, 1.0f});
  EXPECT_THROW(validate(programmatic), DataError);
}

}  // namespace
}  // namespace timclr::learn

namespace timclr::learn {
namespace {

// A run recorded before a setting existed resumes when the setting is at the value that means
// what the run did (--freeze none, --depth-encoding raw, also inside learner-options), and is
// refused at any other value, naming it.
TEST(Settings, ARunFromBeforeASettingResumesAtItsOldMeaning) {
  // The old meanings are declared with the settings themselves (added_later), once.
  const auto before = resume_defaults({&finetune_options(), &pretrain_options(), &find_learner("timclr").options});
  const std::map<std::string, nlohmann::json> expected = {
      {"freeze", "none"},    {"depth-encoding", "raw"}, {"precision", "fp32"},
      {"loss-scale", "off"}, {"channels-last", "auto"}, {"loss-scale-growth-interval", 2000}};
  EXPECT_EQ(before, expected);
  const nlohmann::json saved = {{"lr", 0.01}, {"learner-options", {{"tau", 0.2}}}};
  nlohmann::json now = saved;
  now["freeze"] = "none";
  now["learner-options"]["depth-encoding"] = "raw";
  EXPECT_NO_THROW(check_resume_settings("run", saved, now, {}, before));
  now["freeze"] = "encoder";
  try {
    check_resume_settings("run", saved, now, {}, before);
    ADD_FAILURE() << "a run made without --freeze resumed frozen";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("another --freeze (unset there, \"encoder\" now)"), std::string::npos)
        << e.what();
  }
  now["freeze"] = "none";
  now["learner-options"]["depth-encoding"] = "colorjet";
  EXPECT_THROW(check_resume_settings("run", saved, now, {}, before), DataError);
  // Any other new key is still refused.
  now = saved;
  now["tau2"] = 1;
  EXPECT_THROW(check_resume_settings("run", saved, now, {}, before), DataError);
}

}  // namespace
}  // namespace timclr::learn

namespace timclr::learn {
namespace {

// Every job table goes through JSON (what `timclr learn options` prints and the study reads)
// and comes back the same: name, default and its type, help, range; each range still refuses
// what it refused, and a list of another shape is refused, naming where.
TEST(Settings, EveryDeclarationComesBackFromJson) {
  std::vector<std::pair<std::string, const std::vector<OptionDecl>*>> tables = {{"pretrain", &pretrain_options()},
                                                                                {"finetune", &finetune_options()}};
  for (const auto& l : learners()) tables.emplace_back(l.name, &l.options);
  std::size_t ranged = 0;
  for (const auto& [name, decls] : tables) {
    const auto back = options_from_json(nlohmann::json::parse(options_to_json(*decls).dump()), name);
    ASSERT_EQ(back.size(), decls->size()) << name;
    for (std::size_t k = 0; k < back.size(); ++k) {
      const auto &a = (*decls)[k], &b = back[k];
      EXPECT_EQ(a.name, b.name);
      EXPECT_EQ(a.value, b.value) << a.name;
      // The type as typed_option reads it (JSON text keeps no int64 / uint64 distinction).
      const auto kind = [](const nlohmann::json& v) {
        return v.is_boolean() ? 0 : v.is_number_integer() ? 1 : v.is_number() ? 2 : v.is_string() ? 3 : 4;
      };
      EXPECT_EQ(kind(a.value), kind(b.value)) << a.name;
      EXPECT_EQ(a.help, b.help) << a.name;
      EXPECT_EQ(a.range.describe(), b.range.describe()) << a.name;
      if (a.range.empty()) continue;
      ++ranged;
      const nlohmann::json outside = !a.range.choices.empty() ? nlohmann::json("no-such-choice")
                                     : a.range.min            ? nlohmann::json(*a.range.min - 1)
                                                              : nlohmann::json(*a.range.max + 1);
      EXPECT_THROW(typed_option(b, outside, "t"), DataError) << a.name << " " << outside;
      EXPECT_NO_THROW(typed_option(b, a.value, "t")) << a.name;
    }
  }
  EXPECT_GT(ranged, 20u);
  EXPECT_THROW(options_from_json(nlohmann::json::object(), "x"), DataError);
  EXPECT_THROW(options_from_json(nlohmann::json::parse(R"([{"name": "a"}])"), "x"), DataError);
  EXPECT_THROW(options_from_json(nlohmann::json::parse(R"([{"name": "a", "default": 1, "range": {"min": "0"}}])"), "x"),
               DataError);
}

}  // namespace
}  // namespace timclr::learn
