// TimCLR (Fung, Benhabib, Nejat 2023): MoCo v3 over natural pairs Δt apart, with three
// representations per view and the multimodal contrastive loss
//   L_MCL = λ_RGBD L_RGBD + λ_RGB,D L_RGB,D + λ_D,RGB L_D,RGB            (docs/method.md, stage 1)
// "No crossmodal loss" (the paper's ablation) is --lambda-rgb-d 0 --lambda-d-rgb 0.
#include "liblearn/learners/momentum_learner.hpp"

namespace timclr::learn {

namespace {

std::shared_ptr<Learner> make(const nlohmann::json& o) {
  return std::make_shared<MomentumLearner>(
      o, std::vector<ContrastTerm>{{"rgbd", "rgbd", "rgbd", o.at("lambda-rgbd").get<double>()},
                                   {"rgb_d", "rgb", "depth", o.at("lambda-rgb-d").get<double>()},
                                   {"d_rgb", "depth", "rgb", o.at("lambda-d-rgb").get<double>()}});
}

}  // namespace

LearnerInfo timclr_learner() {
  return {"timclr", "TimCLR: RGB-D MoCo v3 with the crossmodal loss L_MCL (the paper's method)",
          merge_options(merge_options(encoder_options(), momentum_options()),
                        {{"lambda-rgbd", 1.0, "λ_RGBD, weight of L_RGBD (fused q vs fused k)", at_least(0)},
                         {"lambda-rgb-d", 1.0, "λ_RGB,D, weight of L_RGB,D (RGB q vs depth k)", at_least(0)},
                         {"lambda-d-rgb", 1.0, "λ_D,RGB, weight of L_D,RGB (depth q vs RGB k)", at_least(0)},
                         {"unimodal-at", "fusion",
                          "where q^RGB and q^D pool: fusion (the backbones are C1..fuse-at, the paper) or c5 "
                          "(whole ResNet-18 backbones: an ablation, not the paper's layout)",
                          one_of({"fusion", "c5"})}}),
          make};
}

}  // namespace timclr::learn
