#include "liblearn/train/runner_settings.hpp"

namespace timclr::learn {

const std::vector<Setting<RunnerSettings>>& RunnerSettings::settings() {
  using S = RunnerSettings;
  static const std::vector<Setting<S>> rows = {
      setting("seed", &S::seed, "seeds the weights, the shuffle and every augmentation",
              between(0, 9007199254740992.0)),
      setting("threads", &S::threads, "libtorch threads (0 = one per core, or OMP_NUM_THREADS)", between(0, 1024)),
      setting("data-threads", &S::data_threads, "augmentation threads, working ahead of the model", between(1, 256)),
      setting("checkpoint-every", &S::checkpoint_every, "optimiser steps between checkpoints", at_least(1)),
      setting("log-every", &S::log_every,
              "seconds between progress lines when stderr is not a terminal (a log); 0 = none", between(0, 86400)),
      setting("keep-checkpoints", &S::keep_checkpoints,
              "keep every checkpoint under RUN_DIR/checkpoints/ (not only the last)"),
      setting("device", &S::device, "cpu or cuda (cuda needs a libtorch built with it)", one_of({"cpu", "cuda"})),
      setting("verify", &S::verify, "verify the training data's checksums before training"),
      setting("deterministic", &S::deterministic,
              "deterministic cuDNN and algorithms (CUDA: resume bit for bit like on CPU, somewhat slower)"),
      setting("sync-bn", &S::sync_bn,
              "data-parallel: BatchNorm over the global batch (false: each rank's own batch, no all-reduce per BN "
              "layer)"),
      added_later(
          setting("precision", &S::precision,
                  "the forward pass's autocast: fp32, bf16 or fp16 (CUDA only); auto: bf16 on a CUDA GPU of compute "
                  "capability 8.0 or newer, fp16 on an older one, fp32 on a CPU",
                  one_of({"auto", "fp32", "bf16", "fp16"})),
          "fp32"),
      added_later(
          setting("loss-scale", &S::loss_scale,
                  "dynamic loss scaling (PyTorch's GradScaler: skip a step whose gradients overflow and halve the "
                  "scale): dynamic or off; auto: dynamic with fp16, off otherwise",
                  one_of({"auto", "dynamic", "off"})),
          "off"),
      added_later(setting("loss-scale-growth-interval", &S::loss_scale_growth_interval,
                          "dynamic loss scaling: clean steps before the scale doubles", between(1, 1e9)),
                  2000),
      added_later(
          setting("channels-last", &S::channels_last,
                  "train with channels-last (NHWC) weights and inputs: auto (on CUDA, where cuDNN's NHWC kernels pay), "
                  "true or false; the layout changes how convolutions run, not the checkpoint or export",
                  one_of({"auto", "true", "false"})),
          "auto"),
  };
  return rows;
}

RunnerSettings RunnerSettings::of(const nlohmann::json& resolved) {
  RunnerSettings s;
  apply_settings(s, settings(), resolved);
  return s;
}

}  // namespace timclr::learn
