#pragma once
// The MoCo v3 machinery that TimCLR and the MoCo v3 baseline share (moco-v3 moco/builder.py,
// docs/method.md): a query encoder with projectors and predictors, a momentum (key) encoder with
// projectors only, θ_k starting as an exact copy of θ_q and updated as θ_k ← m θ_k + (1 − m) θ_q
// over parameters only (BN buffers are the key encoder's own, from running it in training mode),
// no gradient into the key side, and a loss that is a weighted sum of L_CL terms between a query
// representation of one view and a key representation of the other.
#include <string>
#include <vector>

#include "liblearn/backbones/mlp.hpp"
#include "liblearn/learners/learner.hpp"

namespace timclr::learn {

// One symmetric term: weight · [L_CL(q1^query, k2^key) + L_CL(q2^query, k1^key)].
struct ContrastTerm {
  std::string name;   // logged as "loss_<name>"
  std::string query;  // "rgbd" | "rgb" | "depth"
  std::string key;
  double weight = 1.0;
};

// Options of every momentum learner: tau, momentum, momentum-cosine.
std::vector<OptionDecl> momentum_options();

class MomentumLearner : public Learner {
 public:
  MomentumLearner(const nlohmann::json& options, std::vector<ContrastTerm> terms);
  LossOutput loss(const PairBatch& batch, const StepContext& ctx) override;
  void after_step(const StepContext& ctx) override;
  void on_weights_loaded() override;
  std::vector<std::pair<std::string, double>> scalars(const StepContext& ctx) const override;
  RgbdEncoder encoder() const override { return encoder_; }
  std::vector<std::string> representations() const override { return reps_; }
  // m at a step: constant, or 1 − (1 − m0)(cos(π t / T) + 1) / 2 with momentum-cosine.
  double momentum_at(const StepContext& ctx) const;

 private:
  struct Heads {
    Mlp projector{nullptr}, predictor{nullptr};
  };
  std::vector<ContrastTerm> terms_;
  std::vector<std::string> reps_;  // the representations the terms use
  Needs needs_;
  double tau_, m0_;
  bool cosine_;
  RgbdEncoder encoder_{nullptr}, key_encoder_{nullptr};
  std::map<std::string, Heads> query_heads_, key_heads_;               // key heads have no predictor
  std::vector<std::pair<torch::Tensor, torch::Tensor>> param_pairs_;   // (θ_q, θ_k)
  std::vector<std::pair<torch::Tensor, torch::Tensor>> buffer_pairs_;  // BN buffers, copied at start only
};

}  // namespace timclr::learn
