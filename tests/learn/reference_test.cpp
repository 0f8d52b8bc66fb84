// liblearn against PyTorch in Python on the same tensors (tests/learn/reference.py): the ResNet-18
// trunk against torchvision's, the losses, LARS, and the state-dict files in both directions.
#include <gtest/gtest.h>

#include <cstdlib>
#include <sstream>

#include "learn/learn_fixture.hpp"
#include "libdata/core/error.hpp"
#include "liblearn/backbones/mlp.hpp"
#include "liblearn/backbones/rgbd_encoder.hpp"
#include "liblearn/io/state_dict.hpp"
#include "liblearn/learners/learner.hpp"
#include "liblearn/learners/losses.hpp"
#include "liblearn/pretrain/pretrain_job.hpp"
#include "liblearn/train/optimizer.hpp"
#include "support/test_support.hpp"

namespace timclr::learn {
namespace {

using test::reference_script;
using test::run_command;
using test::ScratchDir;
using test::torch_python;

// The device of the comparisons that may run on a GPU: TIMCLR_TEST_DEVICE (cpu by default).
std::string test_device() {
  const char* d = std::getenv("TIMCLR_TEST_DEVICE");
  const std::string name = d == nullptr ? "cpu" : d;
  if (name == "cuda") {
    at::globalContext().setAllowTF32CuDNN(false);
    at::globalContext().setAllowTF32CuBLAS(false);
  }
  return name;
}

std::string python(const std::string& args) { return torch_python() + " " + reference_script() + " " + args; }

TEST(Reference, PythonWithTorchIsInstalled) {
  ASSERT_FALSE(torch_python().empty()) << "/usr/bin/python3 needs python3-torch and python3-torchvision "
                                          "(scripts/setup installs them)";
}

TEST(Reference, TrunkLoadedFromTorchvisionFileGivesTorchvisionBlocks) {
  ASSERT_FALSE(torch_python().empty());
  ScratchDir dir("learn-backbone");
  const auto gen = run_command(python("backbone " + dir.path().string()));
  ASSERT_EQ(gen.status, 0) << gen.output;
  // Whole ResNet-18 backbones (unimodal-at c5, the baselines' layout): C1..C5 all compared.
  RgbdEncoder encoder(EncoderConfig{1.0, Block::c3, Block::c5});
  std::ostringstream log;
  const auto report = init_trunk_from_file(*encoder, dir / "resnet18.pth", "rgb.", log);  // an OrderedDict file
  EXPECT_EQ(report.loaded.size(), 120u) << log.str();  // resnet18's 122 entries but fc.weight and fc.bias
  EXPECT_EQ(report.skipped.size(), 2u);
  EXPECT_TRUE(report.mismatched.empty());
  encoder->eval();
  // TIMCLR_TEST_DEVICE=cuda (scripts/gpu-check) runs the same comparison on a GPU, TF32 off.
  const torch::Device device(test_device());
  encoder->to(device);
  const auto x = read_state_dict(dir / "input.pt").tensors.at("x").to(device);
  const auto want = read_state_dict(dir / "blocks.pt").tensors;
  torch::NoGradGuard no_grad;
  const auto got = encoder->rgb_trunk_module()->forward_blocks(x);
  ASSERT_EQ(got.size(), 5u);
  for (int b = 0; b < 5; ++b) {
    const auto& ref = want.at("c" + std::to_string(b + 1));
    ASSERT_EQ(got[b].sizes(), ref.sizes()) << "C" << b + 1;
    const double err = (got[b].cpu() - ref).abs().max().item<double>();
    EXPECT_LE(err, 1e-5) << "C" << b + 1 << " max |C++ - torchvision| " << err;
  }
}

TEST(Reference, DepthTrunkTakesRgbConv1AveragedOverChannels) {
  ASSERT_FALSE(torch_python().empty());
  ScratchDir dir("learn-depth-init");
  ASSERT_EQ(run_command(python("backbone " + dir.path().string())).status, 0);
  RgbdEncoder encoder(EncoderConfig{1.0, Block::c3});
  std::ostringstream log;
  const auto report = init_trunk_from_file(*encoder, dir / "resnet18.pth", "depth.", log);
  ASSERT_EQ(report.adapted.size(), 1u) << log.str();
  const auto file = read_state_dict(dir / "resnet18.pth").tensors.at("conv1.weight");
  const auto mine = named_state(*encoder).at("depth.conv1.weight");
  EXPECT_TRUE(torch::equal(mine, file.mean(1, true)));
}

TEST(Reference, TimclrQuerySideAtThePapersLayoutMatchesTorchvisionAndMocoV3Heads) {
  // Width 1 (torchvision's own modules), fusion at C3: q^RGB and q^D from the pooled C3 maps.
  ASSERT_FALSE(torch_python().empty());
  ScratchDir dir("learn-encoder-ref");
  torch::manual_seed(5);
  const nlohmann::json o = {{"mlp-hidden", 64}, {"proj-dim", 32}};
  auto learner = find_learner("timclr").make(resolve_options(find_learner("timclr"), o));
  {
    // Non-trivial BN statistics and affine parameters, so that each is used the same way.
    torch::NoGradGuard no_grad;
    for (auto& [name, t] : learner->named_buffers(true).pairs())
      if (name.find("running_mean") != std::string::npos)
        t.uniform_(-0.2, 0.2);
      else if (name.find("running_var") != std::string::npos)
        t.uniform_(0.5, 1.5);
    for (auto& [name, t] : learner->named_parameters(true).pairs())
      if (name.find("bn") != std::string::npos && name.find("weight") != std::string::npos) t.uniform_(0.5, 1.5);
  }
  learner->eval();
  StateDict d;
  d.tensors = named_state(*learner);
  for (auto it = d.tensors.begin(); it != d.tensors.end();)
    it = it->first.rfind("key_", 0) == 0 ? d.tensors.erase(it) : std::next(it);
  const auto rgb = torch::randn({4, 3, 64, 64}), depth = torch::rand({4, 1, 64, 64});
  d.tensors["in_rgb"] = rgb;
  d.tensors["in_depth"] = depth;
  torch::NoGradGuard no_grad;
  const auto reps = learner->encoder()->forward(rgb, depth);
  auto children = learner->named_children();
  const auto head = [&](const std::string& name) { return children[name]->as<MlpImpl>(); };
  for (const std::string r : {"rgbd", "rgb", "depth"})
    d.tensors["q_" + r] = head("predictor_" + r)->forward(head("projector_" + r)->forward(representation(reps, r)));
  d.tensors["proj_layers"] = torch::tensor(2);
  d.tensors["mlp_hidden"] = torch::tensor(64);
  d.tensors["proj_dim"] = torch::tensor(32);
  EXPECT_EQ(reps.rgb.size(1), 128);  // C3's width: the unimodal representation is the pooled C3
  write_state_dict(dir / "encoder.pt", d);
  const auto res = run_command(python("encoder " + (dir / "encoder.pt").string()));
  EXPECT_EQ(res.status, 0) << res.output;
}

TEST(Reference, LossesAgreeWithPyTorch) {
  ASSERT_FALSE(torch_python().empty());
  ScratchDir dir("learn-losses");
  torch::manual_seed(3);
  StateDict d;
  const double tau = 0.2, lambda = 0.0051;
  for (const char* n : {"q1", "q2", "k1", "k2", "qr1", "qr2", "kr1", "kr2", "qd1", "qd2", "kd1", "kd2"})
    d.tensors[n] = torch::randn({16, 32});
  d.tensors["z1"] = torch::randn({16, 24});
  d.tensors["z2"] = d.tensors["z1"] + 0.5 * torch::randn({16, 24});
  const auto& t = d.tensors;
  const double lr = 1.0, lrd = 0.5, ldr = 0.25;
  const auto l_rgbd = contrastive_loss(t.at("q1"), t.at("k2"), tau) + contrastive_loss(t.at("q2"), t.at("k1"), tau);
  const auto l_rgb_d =
      contrastive_loss(t.at("qr1"), t.at("kd2"), tau) + contrastive_loss(t.at("qr2"), t.at("kd1"), tau);
  const auto l_d_rgb =
      contrastive_loss(t.at("qd1"), t.at("kr2"), tau) + contrastive_loss(t.at("qd2"), t.at("kr1"), tau);
  d.tensors["l_cl"] = contrastive_loss(t.at("q1"), t.at("k2"), tau);
  d.tensors["l_rgbd"] = l_rgbd;
  d.tensors["l_rgb_d"] = l_rgb_d;
  d.tensors["l_d_rgb"] = l_d_rgb;
  d.tensors["l_mcl"] = lr * l_rgbd + lrd * l_rgb_d + ldr * l_d_rgb;
  d.tensors["nt_xent"] = nt_xent_loss(t.at("z1"), t.at("z2"), tau);
  d.tensors["barlow"] = barlow_twins_loss(t.at("z1"), t.at("z2"), lambda);
  d.tensors["tau"] = torch::tensor(tau);
  d.tensors["lambda_offdiag"] = torch::tensor(lambda);
  d.tensors["lambda_rgbd"] = torch::tensor(lr);
  d.tensors["lambda_rgb_d"] = torch::tensor(lrd);
  d.tensors["lambda_d_rgb"] = torch::tensor(ldr);
  write_state_dict(dir / "losses.pt", d);
  const auto res = run_command(python("losses " + (dir / "losses.pt").string()));
  EXPECT_EQ(res.status, 0) << res.output;
}

TEST(Reference, LarsMatchesAPythonReimplementation) {
  ASSERT_FALSE(torch_python().empty());
  ScratchDir dir("learn-lars");
  torch::manual_seed(5);
  auto w = torch::randn({4, 3}).set_requires_grad(true);
  auto b = torch::randn({4}).set_requires_grad(true);
  OptimizerConfig config;
  config.kind = "lars";
  config.weight_decay = 0.01;  // large enough to matter
  Optimizer opt({{"w", w}, {"b", b}}, config);
  StateDict d;
  d.tensors["w_0"] = w.detach().clone();
  d.tensors["b_0"] = b.detach().clone();
  const int steps = 4;
  const double lr = 0.3;
  for (int s = 0; s < steps; ++s) {
    const auto gw = torch::randn({4, 3}), gb = torch::randn({4});
    w.mutable_grad() = gw.clone();
    b.mutable_grad() = gb.clone();
    d.tensors["w_grad_" + std::to_string(s)] = gw;
    d.tensors["b_grad_" + std::to_string(s)] = gb;
    opt.step(lr);
    d.tensors["w_" + std::to_string(s + 1)] = w.detach().clone();
    d.tensors["b_" + std::to_string(s + 1)] = b.detach().clone();
  }
  d.tensors["lr"] = torch::tensor(lr);
  d.tensors["wd"] = torch::tensor(config.weight_decay);
  d.tensors["momentum"] = torch::tensor(config.momentum);
  d.tensors["trust"] = torch::tensor(config.trust);
  d.tensors["steps"] = torch::tensor(steps);
  write_state_dict(dir / "lars.pt", d);
  const auto res = run_command(python("lars " + (dir / "lars.pt").string()));
  EXPECT_EQ(res.status, 0) << res.output;
}

TEST(Reference, PlainDictWrittenByTorchSaveReadsToo) {
  ASSERT_FALSE(torch_python().empty());
  ScratchDir dir("learn-plain");
  const auto file = (dir / "plain.pt").string();
  const auto res = run_command(torch_python() +
                               " -c \"import torch; torch.save({'a': torch.arange(6.).view(2,3)[:, 1:], "
                               "'n': torch.tensor([7], dtype=torch.int64), 'meta': {'k': 1.5, 's': 'x'}}, '" +
                               file + "')\"");
  ASSERT_EQ(res.status, 0) << res.output;
  const auto d = read_state_dict(file);
  EXPECT_TRUE(torch::equal(d.tensors.at("a"), torch::tensor({{1.f, 2.f}, {4.f, 5.f}})));  // a strided view
  EXPECT_EQ(d.tensors.at("n").item<std::int64_t>(), 7);
  EXPECT_EQ(d.metadata.at("meta").at("s"), "x");
}

TEST(Reference, LegacyFileGetsTheConversionCommand) {
  ASSERT_FALSE(torch_python().empty());
  ScratchDir dir("learn-legacy");
  const auto file = (dir / "old.pth").string();
  ASSERT_EQ(run_command(torch_python() + " -c \"import torch; torch.save({'a': torch.ones(2)}, '" + file +
                        "', _use_new_zipfile_serialization=False)\"")
                .status,
            0);
  try {
    read_state_dict(file);
    FAIL() << "a legacy file was accepted";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("_use_new_zipfile_serialization=True"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(file), std::string::npos);
  }
}

}  // namespace
}  // namespace timclr::learn
