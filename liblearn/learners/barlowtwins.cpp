// Barlow Twins (Zbontar et al. 2021) on one representation, the paper's baseline: the
// cross-correlation of the standardised projections driven to the identity,
//   L = Σ_i (1 − C_ii)² + λ Σ_{i≠j} C_ij².
#include "liblearn/learners/losses.hpp"
#include "liblearn/learners/siamese_learner.hpp"

namespace timclr::learn {

namespace {

std::shared_ptr<Learner> make(const nlohmann::json& o) {
  const double lambda = o.at("lambda-offdiag").get<double>();
  // Its own projector: 3 layers, wide output, no BN after the last layer (the loss standardises).
  MlpConfig proj{o.at("proj-layers").get<int>(), 0, o.at("mlp-hidden").get<std::int64_t>(),
                 o.at("proj-dim").get<std::int64_t>(), false};
  return std::make_shared<SiameseLearner>(
      o, proj, "barlow",
      [lambda](const torch::Tensor& z1, const torch::Tensor& z2) { return barlow_twins_loss(z1, z2, lambda); });
}

}  // namespace

LearnerInfo barlowtwins_learner() {
  return {"barlowtwins", "Barlow Twins baseline on one modality (cross-correlation loss)",
          merge_options(
              encoder_options(),
              {{"modality", "rgb", "representation trained: rgb, depth or rgbd", one_of({"rgb", "depth", "rgbd"})},
               {"lambda-offdiag", 0.0051, "λ, weight of the off-diagonal terms", at_least(0)},
               {"proj-layers", 3, "Linear layers in the projector", between(1, 8)},
               {"mlp-hidden", 8192, "projector hidden width (x --width unless given)", at_least(1)},
               {"proj-dim", 8192, "projector output width (x --width unless given)", at_least(1)}}),
          make};
}

}  // namespace timclr::learn
