// The learners as units: the registry, the momentum update, where gradients flow.
#include <gtest/gtest.h>

#include "libdata/core/error.hpp"
#include "liblearn/io/state_dict.hpp"
#include "liblearn/learners/learner.hpp"

namespace timclr::learn {
namespace {

nlohmann::json tiny_options(const std::string& learner, nlohmann::json extra = nlohmann::json::object()) {
  nlohmann::json o = {{"width", 0.125}, {"mlp-hidden", 32}, {"proj-dim", 16}};
  for (const auto& [k, v] : extra.items()) o[k] = v;
  return resolve_options(find_learner(learner), o);
}

PairBatch random_batch(std::int64_t b = 6, std::int64_t s = 32) {
  PairBatch p;
  for (int v = 0; v < 2; ++v) {
    p.rgb[v] = torch::randn({b, 3, s, s});
    p.depth[v] = torch::rand({b, 1, s, s});
  }
  return p;
}

TEST(Learners, RegistryHasThePapersLearners) {
  std::vector<std::string> names;
  for (const auto& l : learners()) names.push_back(l.name);
  EXPECT_EQ(names, (std::vector<std::string>{"timclr", "mocov3", "simclr", "barlowtwins"}));
  // The detector is not a learner: its options are detector_options(), `timclr finetune` trains it.
  EXPECT_THROW(find_learner("myolov4"), DataError);
  for (const auto& l : learners()) EXPECT_NE(l.make, nullptr) << l.name;
  EXPECT_THROW(find_learner("byol"), DataError);
  EXPECT_THROW(resolve_options(find_learner("timclr"), {{"no-such", 1}}), DataError);
  EXPECT_THROW(resolve_options(find_learner("timclr"), {{"tau", "warm"}}), DataError);
}

TEST(Learners, NoGradientReachesTheMomentumEncoder) {
  torch::manual_seed(0);
  auto learner = find_learner("timclr").make(tiny_options("timclr"));
  learner->train();
  const auto out = learner->loss(random_batch(), {0, 10});
  out.loss.backward();
  int key = 0, query_with_grad = 0;
  for (const auto& p : learner->named_parameters(true)) {
    if (p.key().rfind("key_", 0) == 0) {
      ++key;
      EXPECT_FALSE(p.value().requires_grad()) << p.key();
      EXPECT_FALSE(p.value().grad().defined()) << p.key();
    } else if (p.value().grad().defined()) {
      ++query_with_grad;
    }
  }
  EXPECT_GT(key, 0);
  EXPECT_GT(query_with_grad, key);  // the query side also has the predictors
  ASSERT_EQ(out.terms.size(), 3u);
  EXPECT_EQ(out.terms[0].first, "loss_rgbd");
  // L_MCL with λ = 1 is the plain sum of its terms.
  const double sum =
      out.terms[0].second.item<double>() + out.terms[1].second.item<double>() + out.terms[2].second.item<double>();
  EXPECT_NEAR(out.loss.item<double>(), sum, 1e-4);
}

TEST(Learners, MomentumUpdateIsExactAndLeavesBnBuffersAlone) {
  torch::manual_seed(1);
  auto learner = find_learner("mocov3").make(tiny_options("mocov3", {{"momentum", 0.75}}));
  learner->train();
  learner->loss(random_batch(), {0, 10}).loss.backward();
  // Move θ_q so that the update has something to do.
  {
    torch::NoGradGuard g;
    for (auto& p : learner->named_parameters(true))
      if (p.key().rfind("key_", 0) != 0) p.value().add_(0.01);
  }
  const auto before = named_state(*learner);
  std::map<std::string, torch::Tensor> copy;
  for (const auto& [n, t] : before) copy[n] = t.clone();
  learner->after_step({0, 10});
  const auto after = named_state(*learner);
  for (const auto& [n, t] : after) {
    if (n.rfind("key_", 0) != 0) continue;
    const bool buffer = n.find("running_") != std::string::npos || n.find("num_batches") != std::string::npos;
    if (buffer) {
      EXPECT_TRUE(torch::equal(t, copy[n])) << "the momentum update touched buffer " << n;
    } else {
      const auto want = copy[n].clone().mul_(0.75).add_(copy[n.substr(4)], 0.25);
      EXPECT_TRUE(torch::equal(t, want)) << n;
    }
  }
}

TEST(Learners, CosineMomentumRisesToOne) {
  auto learner = find_learner("timclr").make(tiny_options("timclr", {{"momentum-cosine", true}}));
  EXPECT_DOUBLE_EQ(learner->scalars({0, 100})[0].second, 0.99);
  EXPECT_NEAR(learner->scalars({50, 100})[0].second, 0.995, 1e-12);
  EXPECT_DOUBLE_EQ(learner->scalars({100, 100})[0].second, 1.0);
}

TEST(Learners, EveryLearnerAndModalityGivesAFiniteLossAndGradient) {
  for (const auto& l : learners()) {
    for (const std::string modality : {"rgb", "depth", "rgbd"}) {
      if (l.name == "timclr" && modality != "rgbd") continue;
      torch::manual_seed(2);
      nlohmann::json extra = nlohmann::json::object();
      if (l.name != "timclr") extra["modality"] = modality;
      if (l.name == "barlowtwins") extra["mlp-hidden"] = 32, extra["proj-dim"] = 32;
      auto learner = l.make(tiny_options(l.name, extra));
      learner->train();
      const auto out = learner->loss(random_batch(), {0, 1});
      ASSERT_TRUE(std::isfinite(out.loss.item<double>())) << l.name << " " << modality;
      out.loss.backward();
      double g = 0;
      for (const auto& p : learner->parameters())
        if (p.grad().defined()) g += p.grad().abs().sum().item<double>();
      EXPECT_GT(g, 0) << l.name << " " << modality;
    }
  }
}

TEST(Learners, FusionPointChangesTheFusedTrunk) {
  for (const std::string at : {"c3", "c4", "c5"}) {
    auto learner = find_learner("timclr").make(tiny_options("timclr", {{"fuse-at", at}}));
    const auto names = named_state(*learner->encoder());
    EXPECT_EQ(names.count("rgbd.layer3.0.conv1.weight"), at == "c3" ? 1u : 0u) << at;
    EXPECT_EQ(names.count("rgbd.layer4.0.conv1.weight"), at == "c5" ? 0u : 1u) << at;
    const auto reps = learner->encoder()->forward(torch::randn({2, 3, 32, 32}), torch::rand({2, 1, 32, 32}));
    EXPECT_EQ(reps.rgbd.size(1), learner->encoder()->representation_dim("rgbd"));
  }
}

}  // namespace
}  // namespace timclr::learn
