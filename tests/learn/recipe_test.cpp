// The encoder and recipe as the paper and moco-v3 build them: unimodal representations pooled at
// the fusion point's block, zero-init residuals, a warm-up that fits the run, and every declared
// learner option range-checked where it is resolved.
#include <gtest/gtest.h>

#include <functional>
#include <map>
#include <optional>
#include <set>

#include "libdata/core/error.hpp"
#include "liblearn/finetune/detector_run.hpp"
#include "liblearn/finetune/finetune_job.hpp"
#include "liblearn/io/state_dict.hpp"
#include "liblearn/learners/learner.hpp"
#include "liblearn/pretrain/pretrain_job.hpp"
#include "liblearn/train/optimizer.hpp"

namespace timclr::learn {
namespace {

nlohmann::json tiny(const std::string& learner, nlohmann::json extra = nlohmann::json::object()) {
  nlohmann::json o = {{"width", 0.125}, {"mlp-hidden", 32}, {"proj-dim", 16}};
  for (const auto& [k, v] : extra.items()) o[k] = v;
  return resolve_options(find_learner(learner), o);
}

std::set<std::string> layers_of(const std::map<std::string, torch::Tensor>& state, const std::string& prefix) {
  std::set<std::string> out;
  for (const auto& [name, _] : state)
    if (name.rfind(prefix, 0) == 0) out.insert(name.substr(0, name.find('.', prefix.size())));
  return out;
}

TEST(Recipe, UnimodalRepresentationsPoolAtTheFusionPointsBlock) {
  torch::manual_seed(0);
  const auto rgb = torch::randn({3, 3, 64, 64}), depth = torch::rand({3, 1, 64, 64});
  for (const std::string at : {"c3", "c4", "c5"}) {
    SCOPED_TRACE(at);
    auto learner = find_learner("timclr").make(tiny("timclr", {{"fuse-at", at}}));
    auto encoder = learner->encoder();
    encoder->eval();
    const int last = at[1] - '0';
    // The backbones are C1..C(fuse-at): conv1, bn1, layer1 .. layer(fuse-at - 1), nothing after.
    std::set<std::string> want = {"rgb.conv1", "rgb.bn1"};
    for (int k = 1; k < last; ++k) want.insert("rgb.layer" + std::to_string(k));
    EXPECT_EQ(layers_of(named_state(*encoder), "rgb."), want);
    torch::NoGradGuard no_grad;
    const auto reps = encoder->forward(rgb, depth);
    const auto blocks = encoder->rgb_trunk_module()->forward_blocks(rgb);
    ASSERT_EQ(blocks.size(), static_cast<std::size_t>(last));
    EXPECT_TRUE(torch::allclose(reps.rgb, blocks.back().mean({2, 3})));
    const auto d = encoder->depth_trunk_module()->forward_blocks(depth);
    EXPECT_TRUE(torch::allclose(reps.depth, d.back().mean({2, 3})));
    EXPECT_EQ(reps.rgb.size(1), block_channels(parse_block(at), 0.125));
    EXPECT_EQ(reps.rgbd.size(1), block_channels(Block::c5, 0.125));
    EXPECT_EQ(encoder->representation_dim("rgb"), reps.rgb.size(1));
  }
}

TEST(Recipe, WholeResNetBackbonesOnlyForTheBaselinesAndTheAblation) {
  const auto has_layer4 = [](const std::shared_ptr<Learner>& l) {
    return named_state(*l->encoder()).count("rgb.layer4.1.bn2.weight") == 1;
  };
  EXPECT_FALSE(has_layer4(find_learner("timclr").make(tiny("timclr"))));
  EXPECT_TRUE(has_layer4(find_learner("timclr").make(tiny("timclr", {{"unimodal-at", "c5"}}))));
  for (const std::string l : {"mocov3", "simclr", "barlowtwins"}) {
    nlohmann::json extra = {{"modality", "rgb"}};
    if (l == "barlowtwins") extra["proj-dim"] = 32;
    const auto learner = find_learner(l).make(tiny(l, extra));
    EXPECT_TRUE(has_layer4(learner)) << l << ": the paper's baselines use a whole ResNet-18";
    const auto reps =
        learner->encoder()->forward(torch::randn({2, 3, 32, 32}), torch::rand({2, 1, 32, 32}), needs_for("rgb"));
    EXPECT_EQ(reps.rgb.size(1), block_channels(Block::c5, 0.125)) << l;
  }
}

TEST(Recipe, ZeroInitResidualSetsEveryBlocksLastBnWeightToZero) {
  for (const auto& info : learners()) {
    if (!info.make) continue;
    nlohmann::json extra = nlohmann::json::object();
    if (info.name == "barlowtwins") extra["proj-dim"] = 32;
    for (const bool zero : {true, false}) {
      extra["zero-init-residual"] = zero;
      const auto state = named_state(*info.make(tiny(info.name, extra))->encoder());
      int blocks = 0;
      for (const auto& [name, t] : state) {
        if (name.size() < 11 || name.compare(name.size() - 11, 11, ".bn2.weight") != 0) continue;
        ++blocks;
        EXPECT_EQ(t.abs().max().item<double>(), zero ? 0.0 : 1.0) << info.name << " " << name;
        EXPECT_EQ(t.min().item<double>(), zero ? 0.0 : 1.0) << info.name << " " << name;
      }
      EXPECT_GE(blocks, 8) << info.name;  // every BasicBlock of the encoder
    }
  }
}

TEST(Recipe, ShortRunsReachTheirBaseLearningRate) {
  std::string notice;
  // Today's pretrain default (10 warm-up epochs of 100) with --max-steps 20 of 50-step epochs.
  const auto w = warmup_steps(10.0, 50, 100, 20, notice);
  EXPECT_EQ(w, 2);  // the schedule's 10 % of the run
  EXPECT_NE(notice.find("capped at 2 steps"), std::string::npos) << notice;
  double peak = 0;
  for (std::int64_t s = 0; s < 20; ++s) peak = std::max(peak, warmup_cosine_lr(0.1, s, w, 20));
  EXPECT_DOUBLE_EQ(peak, 0.1);
  EXPECT_LT(warmup_cosine_lr(0.1, 19, w, 20), 0.01);  // and the cosine runs
  // A warm-up that fits is left alone, with no notice.
  EXPECT_EQ(warmup_steps(10.0, 50, 100, 5000, notice), 500);
  EXPECT_TRUE(notice.empty());
  // A warm-up as long as the whole schedule is refused, naming the flags.
  try {
    warmup_steps(30.0, 10, 26, 260, notice);
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("--warmup-epochs"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--epochs"), std::string::npos) << e.what();
  }
}

// A value just outside `r`, or nullopt for an empty range.
std::optional<nlohmann::json> outside(const OptionDecl& d) {
  const auto& r = d.range;
  if (!r.choices.empty()) return nlohmann::json("no-such-" + d.name);
  const bool integer = d.value.is_number_integer();
  if (r.min) {
    const double lo = *r.min;
    if (integer) return nlohmann::json(static_cast<std::int64_t>(r.min_open ? lo : lo - 1));
    return nlohmann::json(r.min_open ? lo : lo - 0.5);
  }
  if (r.max) {
    const double hi = *r.max;
    if (integer) return nlohmann::json(static_cast<std::int64_t>(r.max_open ? hi : hi + 1));
    return nlohmann::json(r.max_open ? hi : hi + 0.5);
  }
  return std::nullopt;
}

// Options whose values are paths or free text: no range to check.
const std::set<std::string> kFreeText = {"shards", "out",  "init-rgb",    "init-depth", "data",
                                         "val",    "init", "init-fusion", "anchors"};

void expect_every_option_refused(const std::vector<OptionDecl>& decls, const std::string& table,
                                 const std::function<void(const nlohmann::json&)>& resolve) {
  for (const auto& d : decls) {
    SCOPED_TRACE(table + " --" + d.name);
    if (d.value.is_boolean()) continue;
    if (d.value.is_string() && kFreeText.count(d.name)) continue;
    const auto bad = outside(d);
    ASSERT_TRUE(bad.has_value()) << "a numeric or enumerated option without a declared range";
    try {
      resolve({{d.name, *bad}});
      ADD_FAILURE() << "--" << d.name << " " << bad->dump() << " was accepted";
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find("--" + d.name), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("expected"), std::string::npos) << e.what();
    }
    if (d.range.min && d.range.max && !d.value.is_number_integer()) {  // and the other end
      try {
        resolve({{d.name, *d.range.max + (d.range.max_open ? 0.0 : 0.5)}});
        ADD_FAILURE() << "--" << d.name << " above its range was accepted";
      } catch (const DataError&) {
      }
    }
  }
}

TEST(Recipe, EveryDeclaredOptionRefusesAValueOutsideItsRange) {
  expect_every_option_refused(pretrain_options(), "pretrain",
                              [](const nlohmann::json& s) { resolve_pretrain_config(s); });
  expect_every_option_refused(finetune_options(), "finetune",
                              [](const nlohmann::json& s) { resolve_finetune_config(s); });
  for (const auto& info : learners())
    expect_every_option_refused(info.options, info.name, [&](const nlohmann::json& s) { resolve_options(info, s); });
  // The two the issue names: an empty-module fusion point and a crop that takes sqrt(< 0).
  EXPECT_THROW(resolve_options(find_learner("timclr"), {{"fuse-at", "c2"}}), DataError);
  EXPECT_THROW(resolve_pretrain_config({{"crop-min", 0.0}}), DataError);
  EXPECT_THROW(resolve_pretrain_config({{"crop-min", 1.5}}), DataError);
}

}  // namespace
}  // namespace timclr::learn
