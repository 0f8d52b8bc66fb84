#pragma once
// `timclr pretrain`: a learner trained on a pair-shard cache into a run directory.
//   RUN_DIR/config.json     every setting (runner + learner options), the cache's manifest hash;
//                           `--config RUN_DIR/config.json` reruns the job
//   RUN_DIR/holdout.json    the videos held out for `pretrain eval`
//   RUN_DIR/checkpoint.pt   model + momentum encoder + optimiser + position (atomic)
//   RUN_DIR/metrics.jsonl   one record per step;  RUN_DIR/loss.png  the loss curve
// The settings are declared once in pretrain_options() and the learner's LearnerInfo.
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "liblearn/dist/launch_env.hpp"
#include "liblearn/io/state_dict.hpp"
#include "liblearn/learners/learner.hpp"
#include "liblearn/train/runner.hpp"

namespace timclr::learn {

// The runner's settings with their defaults (the learner's own come from its LearnerInfo).
const std::vector<OptionDecl>& pretrain_options();

// Settings that may differ between a run and its --resume (they do not change the numbers,
// or only as thread counts do).
const std::set<std::string>& resume_free_settings();

struct PretrainRequest {
  nlohmann::json settings;  // runner options (pretrain_options names) + "learner-options" object
  bool resume = false;
  bool quiet = false;
  dist::LaunchEnv launch;  // this process's place in a data-parallel run (one process by default)
};

// The full config (defaults filled in, learner options resolved, cache hash added). DataError
// on an unknown learner or option, a value of the wrong type, or an unusable cache.
nlohmann::json resolve_pretrain_config(const nlohmann::json& settings);

// Runs (or resumes) the job. DataError on bad input: an incomplete or unverifiable cache, a
// --size larger than the cache's frames, an init file with wrong shapes, --resume on a run made
// with other settings (naming the setting), a run directory holding another run without --resume.
RunSummary run_pretrain(const PretrainRequest& request);

// The learner of a run directory, built from its config.json and loaded from its checkpoint.
struct LoadedRun {
  nlohmann::json config;
  std::shared_ptr<Learner> learner;
};
LoadedRun load_pretrain_run(const std::filesystem::path& run_dir);
// A learner built as the run's config says, with fresh random weights (seeded), for baselines.
std::shared_ptr<Learner> make_learner(const nlohmann::json& config);

// Loads a torchvision ResNet-18 state dict (or a `pretrain export`) into the encoder's `prefix`
// trunk ("rgb." or "depth."; depth averages conv1 over its input channels). Prints the report to
// `log` and throws DataError on a shape mismatch or when nothing was loaded. A learner's caller
// then calls Learner::on_weights_loaded().
LoadReport init_trunk_from_file(RgbdEncoderImpl& encoder, const std::filesystem::path& file, const std::string& prefix,
                                std::ostream& log);

}  // namespace timclr::learn
