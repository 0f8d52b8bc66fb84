#pragma once
// The learner interface and its registry. A learner is a torch module that holds everything it
// trains and everything it must checkpoint (momentum encoders included), turns a batch of two
// augmented views into named loss terms, and updates what the optimiser does not (momentum).
// It declares its options once (name, type, default, help); `timclr pretrain --list-learners`,
// `--help`, the option parser and config.json are all generated from that declaration.
//
// Adding a learner = one file learners/<name>.cpp defining its LearnerInfo + one row in
// learners/registry.cpp.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "libdata/core/options.hpp"
#include "liblearn/backbones/rgbd_encoder.hpp"
#include "liblearn/train/step.hpp"

namespace timclr::learn {

// Two views of B pairs, on the training device: rgb [B,3,S,S], depth [B,1,S,S] per view.
struct PairBatch {
  torch::Tensor rgb[2], depth[2];
};

class Learner : public torch::nn::Module {
 public:
  // Eq. numbers and names follow docs/method.md. Runs in training mode.
  virtual LossOutput loss(const PairBatch& batch, const StepContext& ctx) = 0;
  // After each optimiser step (the momentum update θ_k ← m θ_k + (1 − m) θ_q).
  virtual void after_step(const StepContext& /*ctx*/) {}
  // After weights were loaded into the query side from outside (--init-rgb ...): momentum
  // learners copy them to the key side again, so θ_k = θ_q still holds at step 0.
  virtual void on_weights_loaded() {}
  // Scalars to log at this step besides the losses (e.g. "m").
  virtual std::vector<std::pair<std::string, double>> scalars(const StepContext& /*ctx*/) const { return {}; }
  // The query-side encoder: what `pretrain export` writes and `pretrain eval` measures.
  virtual RgbdEncoder encoder() const = 0;
  // The representations this learner trains ("rgbd", "rgb", "depth"), for eval and export.
  virtual std::vector<std::string> representations() const = 0;
};

using LearnerFactory = std::shared_ptr<Learner> (*)(const nlohmann::json& options);

struct LearnerInfo {
  std::string name;
  std::string summary;
  std::vector<OptionDecl> options;  // every option the factory reads, with its default
  LearnerFactory make;
};

// The registry table, in listing order.
const std::vector<LearnerInfo>& learners();
// The entry named `name`; DataError listing the known names otherwise.
const LearnerInfo& find_learner(const std::string& name);
// `options` completed with the declared defaults; DataError on an undeclared option or a value
// of the wrong type (naming the option and the learner).
nlohmann::json resolve_options(const LearnerInfo& info, const nlohmann::json& options);

// ---- shared declarations and helpers for the contrastive learners ----

// Encoder and head options: width, fuse-at, zero-init-residual, mlp-hidden, proj-dim,
// proj-layers, pred-layers.
std::vector<OptionDecl> encoder_options();
// The encoder of resolved learner options. The unimodal backbones end at "unimodal-at" where the
// learner declares it (TimCLR: "fusion" = fuse-at, the paper; "c5"); otherwise a learner with
// a unimodal "modality" (the baselines) gets whole ResNet-18s (C5), and an rgbd one fuse-at.
EncoderConfig encoder_config(const nlohmann::json& options);
// "rgb" | "depth" | "rgbd"; DataError otherwise.
Needs needs_for(const std::string& modality);
torch::Tensor representation(const Representations& reps, const std::string& which);

}  // namespace timclr::learn
