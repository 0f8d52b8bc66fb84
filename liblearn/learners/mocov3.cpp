// MoCo v3 (Chen, Xie, He 2021) on one representation, the paper's baseline (Table III):
//   L = L_CL(q1, k2) + L_CL(q2, k1)   on the RGB, depth or fused representation.
#include "liblearn/learners/momentum_learner.hpp"

namespace timclr::learn {

namespace {

std::shared_ptr<Learner> make(const nlohmann::json& o) {
  const auto modality = o.at("modality").get<std::string>();
  needs_for(modality);
  return std::make_shared<MomentumLearner>(o, std::vector<ContrastTerm>{{"cl", modality, modality, 1.0}});
}

}  // namespace

LearnerInfo mocov3_learner() {
  return {"mocov3", "MoCo v3 baseline on one modality (momentum encoder, predictor, L_CL)",
          merge_options(
              merge_options(encoder_options(), momentum_options()),
              {{"modality", "rgb", "representation trained: rgb, depth or rgbd", one_of({"rgb", "depth", "rgbd"})}}),
          make};
}

}  // namespace timclr::learn
