#include "liblearn/learners/momentum_learner.hpp"

#include <cmath>

#include "libdata/core/error.hpp"
#include "liblearn/dist/collectives.hpp"
#include "liblearn/learners/losses.hpp"

namespace timclr::learn {

std::vector<OptionDecl> momentum_options() {
  return {
      {"tau", 0.2, "temperature τ of L_CL (MoCo v3 uses 1.0 at batch 4096; small batches need less)",
       between(0, 100, true)},
      {"momentum", 0.99, "momentum m of the key encoder", between(0, 1)},
      {"momentum-cosine", false, "raise m towards 1 on a half-cosine over the run"},
  };
}

MomentumLearner::MomentumLearner(const nlohmann::json& o, std::vector<ContrastTerm> terms)
    : terms_(std::move(terms)),
      tau_(o.at("tau").get<double>()),
      m0_(o.at("momentum").get<double>()),
      cosine_(o.at("momentum-cosine").get<bool>()) {
  if (!(tau_ > 0)) throw DataError("--tau must be positive");
  if (!(m0_ >= 0 && m0_ <= 1)) throw DataError("--momentum must be in [0, 1]");
  needs_ = {false, false, false};
  for (const auto& t : terms_) {
    for (const auto& r : {t.query, t.key}) {
      needs_for(r);  // validates
      if (std::find(reps_.begin(), reps_.end(), r) == reps_.end()) reps_.push_back(r);
    }
  }
  for (const auto& r : reps_) {
    if (r == "rgbd") needs_.rgbd = true;
    if (r == "rgb") needs_.rgb = true;
    if (r == "depth") needs_.depth = true;
  }
  const auto enc = encoder_config(o);
  encoder_ = register_module("encoder", RgbdEncoder(enc));
  key_encoder_ = register_module("key_encoder", RgbdEncoder(enc));
  // Each representation's projector takes its own width (C5 fused, the fusion point's block unimodal).
  MlpConfig proj{o.at("proj-layers").get<int>(), 0, o.at("mlp-hidden").get<std::int64_t>(),
                 o.at("proj-dim").get<std::int64_t>(), true};
  MlpConfig pred{o.at("pred-layers").get<int>(), proj.out, proj.hidden, proj.out, false};
  for (const auto& r : reps_) {
    proj.in = encoder_->representation_dim(r);
    query_heads_[r].projector = register_module("projector_" + r, Mlp(proj));
    query_heads_[r].predictor = register_module("predictor_" + r, Mlp(pred));
    key_heads_[r].projector = register_module("key_projector_" + r, Mlp(proj));
  }
  // θ_k starts as an exact copy of θ_q (buffers too) and never takes a gradient.
  torch::NoGradGuard no_grad;
  const auto pair_up = [&](torch::nn::Module& q, torch::nn::Module& k) {
    auto qp = q.named_parameters(true), kp = k.named_parameters(true);
    for (const auto& p : qp) {
      auto& kt = kp[p.key()];
      kt.set_requires_grad(false);
      param_pairs_.emplace_back(p.value(), kt);
    }
    auto qb = q.named_buffers(true), kb = k.named_buffers(true);
    for (const auto& b : qb) buffer_pairs_.emplace_back(b.value(), kb[b.key()]);
  };
  pair_up(*encoder_, *key_encoder_);
  for (const auto& r : reps_) pair_up(*query_heads_[r].projector, *key_heads_[r].projector);
  on_weights_loaded();
}

void MomentumLearner::on_weights_loaded() {
  torch::NoGradGuard no_grad;
  for (auto& [q, k] : param_pairs_) k.copy_(q);
  for (auto& [q, k] : buffer_pairs_) k.copy_(q);
}

LossOutput MomentumLearner::loss(const PairBatch& batch, const StepContext& /*ctx*/) {
  // Query side: encoder → projector → predictor, for both views.
  std::map<std::string, torch::Tensor> q[2], k[2];
  for (int v = 0; v < 2; ++v) {
    const auto reps = encoder_->forward(batch.rgb[v], batch.depth[v], needs_);
    for (const auto& r : reps_)
      q[v][r] = query_heads_[r].predictor->forward(query_heads_[r].projector->forward(representation(reps, r)));
  }
  // Key side: no predictor, no gradient, BN in training mode (batch statistics, own running stats).
  {
    torch::NoGradGuard no_grad;
    for (int v = 0; v < 2; ++v) {
      const auto reps = key_encoder_->forward(batch.rgb[v], batch.depth[v], needs_);
      for (const auto& r : reps_) k[v][r] = key_heads_[r].projector->forward(representation(reps, r));
    }
  }
  LossOutput out;
  out.loss = torch::zeros({}, batch.rgb[0].options());
  for (const auto& t : terms_) {
    // e.g. L_RGB,D = L_CL(q1^RGB, k2^D) + L_CL(q2^RGB, k1^D)
    // The keys of every rank are the negatives (MoCo v3's concat_all_gather); labels skip to
    // this rank's rows of the gathered keys.
    const auto off = dist::gathered_offset(q[0][t.query].size(0));
    const auto term = contrastive_loss(q[0][t.query], dist::gather_keys(k[1][t.key]), tau_, off) +
                      contrastive_loss(q[1][t.query], dist::gather_keys(k[0][t.key]), tau_, off);
    out.terms.emplace_back("loss_" + t.name, term.detach());
    if (t.weight != 0) out.loss = out.loss + t.weight * term;
  }
  return out;
}

double MomentumLearner::momentum_at(const StepContext& ctx) const {
  if (!cosine_) return m0_;
  return 1.0 - (1.0 - m0_) * (std::cos(M_PI * ctx.progress()) + 1.0) / 2.0;
}

void MomentumLearner::after_step(const StepContext& ctx) {
  // θ_k ← m θ_k + (1 − m) θ_q, parameters only. The step just taken is ctx.step, so m is the one
  // of the next step's position (MoCo v3 adjusts m per iteration before the update).
  const double m = momentum_at(ctx);
  torch::NoGradGuard no_grad;
  for (auto& [q, k] : param_pairs_) k.mul_(m).add_(q, 1.0 - m);
}

std::vector<std::pair<std::string, double>> MomentumLearner::scalars(const StepContext& ctx) const {
  return {{"m", momentum_at(ctx)}};
}

}  // namespace timclr::learn
