// SimCLR (Chen et al. 2020) on one representation, the paper's baseline: NT-Xent over the 2B
// projections of both views, every other projection of the batch a negative.
#include "liblearn/learners/losses.hpp"
#include "liblearn/learners/siamese_learner.hpp"

namespace timclr::learn {

namespace {

std::shared_ptr<Learner> make(const nlohmann::json& o) {
  const double tau = o.at("tau").get<double>();
  MlpConfig proj{o.at("proj-layers").get<int>(), 0, o.at("mlp-hidden").get<std::int64_t>(),
                 o.at("proj-dim").get<std::int64_t>(), false};
  return std::make_shared<SiameseLearner>(o, proj, "nt_xent", [tau](const torch::Tensor& z1, const torch::Tensor& z2) {
    return nt_xent_loss(z1, z2, tau);
  });
}

}  // namespace

LearnerInfo simclr_learner() {
  return {"simclr", "SimCLR baseline on one modality (NT-Xent, both views in the negatives)",
          merge_options(encoder_options(), {{"modality", "rgb", "representation trained: rgb, depth or rgbd",
                                             one_of({"rgb", "depth", "rgbd"})},
                                            {"tau", 0.2, "NT-Xent temperature", between(0, 100, true)},
                                            {"mlp-hidden", 2048, "projector hidden width", at_least(1)},
                                            {"proj-dim", 128, "projector output width", at_least(1)}}),
          make};
}

}  // namespace timclr::learn
