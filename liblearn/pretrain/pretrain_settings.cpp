#include "liblearn/pretrain/pretrain_settings.hpp"

#include "liblearn/learners/learner.hpp"

namespace timclr::learn {

namespace {

// The learners `timclr pretrain` trains: every row of the table.
std::vector<std::string> pretrain_learner_names() {
  std::vector<std::string> names;
  for (const auto& l : learners()) names.push_back(l.name);
  return names;
}

}  // namespace

const std::vector<Setting<PretrainSettings>>& PretrainSettings::settings() {
  using S = PretrainSettings;
  static const std::vector<Setting<S>> rows = {
      setting("learner", &S::learner, "learner to train (timclr pretrain --list-learners)",
              one_of(pretrain_learner_names())),
      setting("shards", &S::shards, "pair-shard cache to train on (a `timclr pairs build` output)"),
      setting("out", &S::out, "run directory (config, checkpoints, metrics, loss curve)"),
      setting("epochs", &S::epochs, "passes over the training pairs", at_least(1)),
      setting("max-steps", &S::max_steps, "stop after this many optimiser steps (0 = all epochs)", at_least(0)),
      setting("batch", &S::batch,
              "pairs per step, over all ranks (each of N data-parallel ranks takes batch / N); at least 2, as "
              "contrastive losses need negatives",
              at_least(2)),
      setting("pairs", &S::pairs,
              "pair mode: combined (natural pair + augmentation), augment-only (both views from t1), "
              "natural-only (no augmentation)",
              one_of({"combined", "augment-only", "natural-only"})),
      setting("optimizer", &S::optimizer,
              "auto (adamw on a CPU, lars on cuda), lars (MoCo v3's large-batch ResNet recipe), adamw or sgd",
              one_of({"auto", "lars", "adamw", "sgd"})),
      setting("lr", &S::lr, "base learning rate; 0 = 0.6 x batch / 256 for lars and sgd, 1e-3 x batch / 32 for adamw",
              at_least(0)),
      setting("wd", &S::wd, "weight decay (never on biases and BN parameters)", at_least(0)),
      setting("warmup-epochs", &S::warmup_epochs,
              "linear warm-up before the cosine decay (capped within a shorter run)", at_least(0)),
      setting("holdout", &S::holdout, "fraction of videos held out of training for `pretrain eval` (by sample id)",
              between(0, 1, false, true)),
      setting("init-rgb", &S::init_rgb,
              "torchvision ResNet-18 state dict for the RGB trunk (e.g. an ImageNet resnet18-*.pth)"),
      setting("init-depth", &S::init_depth,
              "torchvision ResNet-18 state dict for the depth trunk (conv1 averaged over RGB)"),
  };
  return rows;
}

PretrainSettings PretrainSettings::of(const nlohmann::json& resolved) {
  PretrainSettings s;
  apply_settings(s, settings(), resolved);
  return s;
}

}  // namespace timclr::learn
