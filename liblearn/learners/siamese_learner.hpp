#pragma once
// The shape SimCLR and Barlow Twins share: one encoder and one projector applied to both views
// (no momentum encoder, no predictor), a loss of the two projections z1, z2.
#include <functional>
#include <string>

#include "liblearn/backbones/mlp.hpp"
#include "liblearn/learners/learner.hpp"

namespace timclr::learn {

class SiameseLearner : public Learner {
 public:
  using LossFn = std::function<torch::Tensor(const torch::Tensor& z1, const torch::Tensor& z2)>;
  // `options` has the encoder options and "modality"; `projector` sizes the head.
  SiameseLearner(const nlohmann::json& options, MlpConfig projector, std::string term, LossFn loss);
  LossOutput loss(const PairBatch& batch, const StepContext& ctx) override;
  RgbdEncoder encoder() const override { return encoder_; }
  std::vector<std::string> representations() const override { return {modality_}; }

 private:
  std::string modality_, term_;
  Needs needs_;
  RgbdEncoder encoder_{nullptr};
  Mlp projector_{nullptr};
  LossFn loss_;
};

}  // namespace timclr::learn
