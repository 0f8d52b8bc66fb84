#include "liblearn/learners/siamese_learner.hpp"

namespace timclr::learn {

SiameseLearner::SiameseLearner(const nlohmann::json& o, MlpConfig projector, std::string term, LossFn loss)
    : modality_(o.at("modality").get<std::string>()), term_(std::move(term)), loss_(std::move(loss)) {
  needs_ = needs_for(modality_);
  encoder_ = register_module("encoder", RgbdEncoder(encoder_config(o)));
  projector.in = encoder_->representation_dim(modality_);
  projector_ = register_module("projector_" + modality_, Mlp(projector));
}

LossOutput SiameseLearner::loss(const PairBatch& batch, const StepContext& /*ctx*/) {
  torch::Tensor z[2];
  for (int v = 0; v < 2; ++v)
    z[v] = projector_->forward(representation(encoder_->forward(batch.rgb[v], batch.depth[v], needs_), modality_));
  LossOutput out;
  out.loss = loss_(z[0], z[1]);
  out.terms.emplace_back("loss_" + term_, out.loss.detach());
  return out;
}

}  // namespace timclr::learn
