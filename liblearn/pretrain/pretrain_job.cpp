#include "liblearn/pretrain/pretrain_job.hpp"
#include "liblearn/core/runtime.hpp"

#include <iostream>
#include <optional>
#include <set>
#include <sstream>

#include <torch/torch.h>

#include "libdata/augment/view_params.hpp"
#include "libdata/batches/pair_batch_iterator.hpp"
#include "libdata/core/directory_lock.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/version.hpp"
#include "libdata/shards/shard_reader.hpp"
#include "liblearn/backbones/memory_format.hpp"
#include "liblearn/dist/same_settings.hpp"
#include "liblearn/io/state_dict.hpp"
#include "liblearn/pretrain/pair_sources.hpp"
#include "liblearn/train/checkpoint.hpp"
#include "liblearn/train/host_read.hpp"
#include "liblearn/train/iterator_task.hpp"
#include "liblearn/train/job_config.hpp"

namespace timclr::learn {

namespace fs = std::filesystem;

namespace {
// The learners `timclr pretrain` trains: every row of the table.
std::vector<std::string> pretrain_learner_names() {
  std::vector<std::string> names;
  for (const auto& l : learners()) names.push_back(l.name);
  return names;
}
}  // namespace

const std::vector<OptionDecl>& pretrain_options() {
  static const std::vector<OptionDecl> head = merge_options(
      {
          {"learner", "timclr", "learner to train (timclr pretrain --list-learners)", one_of(pretrain_learner_names())},
          {"shards", "", "pair-shard cache to train on (a `timclr pairs build` output)"},
          {"out", "", "run directory (config, checkpoints, metrics, loss curve)"},
          {"epochs", 100, "passes over the training pairs", at_least(1)},
          {"max-steps", 0, "stop after this many optimiser steps (0 = all epochs)", at_least(0)},
          {"batch", 32,
           "pairs per step, over all ranks (each of N data-parallel ranks takes batch / N); at least 2, as contrastive "
           "losses need negatives",
           at_least(2)},
      },
      // --size and --crop-min: declared by the view recipe that consumes them.
      declarations(augment::AugmentConfig::settings()));
  static const std::vector<OptionDecl> options = merge_options(
      merge_options(
          head,
          {
              {"pairs", "combined",
               "pair mode: combined (natural pair + augmentation), augment-only (both views from t1), "
               "natural-only (no augmentation)",
               one_of({"combined", "augment-only", "natural-only"})},
              {"optimizer", "auto",
               "auto (adamw on a CPU, lars on cuda), lars (MoCo v3's large-batch ResNet recipe), adamw or sgd",
               one_of({"auto", "lars", "adamw", "sgd"})},
              {"lr", 0.0, "base learning rate; 0 = 0.6 x batch / 256 for lars and sgd, 1e-3 x batch / 32 for adamw",
               at_least(0)},
              {"wd", 1e-6, "weight decay (never on biases and BN parameters)", at_least(0)},
              {"warmup-epochs", 10.0, "linear warm-up before the cosine decay (capped within a shorter run)",
               at_least(0)},
              {"holdout", 0.1, "fraction of videos held out of training for `pretrain eval` (by sample id)",
               between(0, 1, false, true)},
              {"init-rgb", "", "torchvision ResNet-18 state dict for the RGB trunk (e.g. an ImageNet resnet18-*.pth)"},
              {"init-depth", "", "torchvision ResNet-18 state dict for the depth trunk (conv1 averaged over RGB)"},
          }),
      runner_options());
  return options;
}

const std::set<std::string>& resume_free_settings() {
  static const std::set<std::string> free = runner_resume_free();
  return free;
}

namespace {

// LARS and SGD: MoCo v3's ResNet rule. AdamW: 1e-3 at batch 32, the rate the studies measured
// learning on a CPU in a few hundred steps (studies/results/README.md), scaled linearly.
double default_lr(const nlohmann::json& c) {
  const double b = c.at("batch").get<double>();
  return c.at("optimizer") == "adamw" ? 1e-3 * b / 32.0 : 0.6 * b / 256.0;
}

// Wraps the augmented batches of a pair source for the runner (no copy: torch::from_blob over
// the iterator's buffers, which live until release()).
class PairTask : public IteratorTask<batches::AugmentedBatchIterator> {
 public:
  PairTask(Learner& learner, const shards::PairSource& source, batches::BatchConfig config, torch::Device device,
           bool channels_last)
      : IteratorTask(source, std::move(config)),
        learner_(learner),
        device_(device),
        format_(channels_last ? at::MemoryFormat::ChannelsLast : at::MemoryFormat::Contiguous) {}
  torch::nn::Module& model() override { return learner_; }
  LossOutput loss(const StepContext& ctx) override {
    auto& batch = this->batch();
    const auto b = static_cast<std::int64_t>(batch.size());
    const std::int64_t s = batch.image_size;
    PairBatch pb;
    for (int v = 0; v < 2; ++v) {
      pb.rgb[v] =
          stage_to_device(torch::from_blob(batch.views[v].rgb.data(), {b, 3, s, s}), device_).contiguous(format_);
      pb.depth[v] =
          stage_to_device(torch::from_blob(batch.views[v].depth.data(), {b, 1, s, s}), device_).contiguous(format_);
    }
    return learner_.loss(pb, ctx);
  }
  void after_step(const StepContext& ctx) override { learner_.after_step(ctx); }
  std::vector<std::pair<std::string, double>> scalars(const StepContext& ctx) const override {
    return learner_.scalars(ctx);
  }

 private:
  Learner& learner_;
  torch::Device device_;
  at::MemoryFormat format_;
};

}  // namespace

nlohmann::json resolve_pretrain_config(const nlohmann::json& settings) {
  if (settings.value("learner", std::string()) == "myolov4")
    throw DataError("myolov4 is the detector (stage 2): timclr finetune trains it, not timclr pretrain");
  nlohmann::json c =
      resolve_declared(pretrain_options(), settings, "timclr pretrain", {"learner-options", "cache", "timclr-version"});
  const auto& info = find_learner(c["learner"].get<std::string>());
  c["learner-options"] = resolve_options(info, settings.value("learner-options", nlohmann::json::object()));
  if (c["shards"].get<std::string>().empty()) throw DataError("--shards CACHE is required");
  if (c["out"].get<std::string>().empty()) throw DataError("--out RUN_DIR is required");
  // --batch (at least 2), --size (32..4096) and --holdout ([0, 1)) are checked by their declared
  // ranges in resolve_declared.
  if (c["optimizer"] == "auto") c["optimizer"] = c["device"] == "cuda" ? "lars" : "adamw";
  if (c["lr"].get<double>() == 0) c["lr"] = default_lr(c);
  const fs::path cache = c["shards"].get<std::string>();
  if (!fs::exists(cache / shards::kManifestName))
    throw DataError(cache.string() + ": not a pair cache (no manifest.json)");
  c["cache"] = {{"manifest_digest", file_digest(cache / shards::kManifestName)}};
  c["timclr-version"] = kVersion;
  return c;
}

std::shared_ptr<Learner> make_learner(const nlohmann::json& config) {
  torch::manual_seed(config.at("seed").get<std::uint64_t>());
  const auto& info = find_learner(config.at("learner").get<std::string>());
  return info.make(resolve_options(info, config.at("learner-options")));
}

LoadReport init_trunk_from_file(RgbdEncoderImpl& encoder, const fs::path& file, const std::string& prefix,
                                std::ostream& log) {
  const auto dict = read_state_dict(file);
  for (const auto& note : dict.notes) log << file.string() << ": " << note << "\n";
  return load_branch(encoder, dict, file.string(), {prefix.substr(0, prefix.size() - 1), {prefix}}, log,
                     "another --width? a ResNet other than 18?");
}

RunSummary run_pretrain(const PretrainRequest& request) {
  nlohmann::json c = resolve_pretrain_config(request.settings);
  const fs::path run_dir = c["out"].get<std::string>();
  const fs::path config_file = run_dir / "config.json";
  // One writer per run directory: a second `pretrain --out RUN` fails at once naming the holder.
  // Rank 0 owns the run directory; the other ranks of a data-parallel run only read it.
  const bool lead = request.launch.rank == 0;
  std::optional<DirectoryLock> lock;
  if (lead) lock.emplace(run_dir, "pretrain");
  if (lead) {
    const auto saved = check_run_directory(run_dir, request.resume);
    if (request.resume) check_resume_settings(run_dir, saved, c, resume_free_settings());
  }

  const fs::path cache = c["shards"].get<std::string>();
  if (c["verify"].get<bool>()) throw_if_unverified(cache, shards::verify_cache(cache).problems, "cache fails");
  shards::ShardReader reader(cache);
  if (reader.size() == 0) throw DataError(cache.string() + ": the cache holds no pairs");
  const auto first = reader.read(0);
  const int side = std::min(first.rgb[0].rows, first.rgb[0].cols);
  const auto size = c["size"].get<int>();
  if (size > side)
    throw DataError("--size " + std::to_string(size) + " is larger than the cache's frames (" +
                    std::to_string(first.rgb[0].cols) + "x" + std::to_string(first.rgb[0].rows) +
                    "): rebuild the cache with a larger --size or train smaller views");

  // Held-out videos never reach training.
  std::vector<std::size_t> train;
  std::set<std::string> videos, trained;
  for (std::size_t i = 0; i < reader.size(); ++i) videos.insert(reader.meta(i).sample);
  const double holdout = c["holdout"].get<double>();
  const auto held = held_out_videos(videos, holdout);
  for (std::size_t i = 0; i < reader.size(); ++i) {
    const auto& sample = reader.meta(i).sample;
    if (held.count(sample) == 0) {
      train.push_back(i);
      trained.insert(sample);
    }
  }
  if (train.size() < static_cast<std::size_t>(c["batch"].get<std::int64_t>()))
    throw DataError("only " + std::to_string(train.size()) + " training pairs (after holding out " +
                    std::to_string(held.size()) + " videos): fewer than one --batch");

  if (lead) {
    fs::create_directories(run_dir);
    if (!request.resume) write_json_atomic(config_file, c);
    write_json_atomic(run_dir / "holdout.json", {{"fraction", c["holdout"]},
                                                 {"held_out_samples", held},
                                                 {"trained_samples", trained},
                                                 {"training_pairs", train.size()}});
  }

  set_threads(c["threads"].get<int>());
  const auto device =
      select_device(c["device"].get<std::string>(), request.launch.local_rank, c["deterministic"].get<bool>());
  const auto place = place_job(request.launch, device, c["batch"].get<std::int64_t>());
  if (place.group) dist::check_same_settings(*place.group, c, rank_free_settings(), device);
  if (place.rank_batch < 2)
    throw DataError("--batch " + c["batch"].dump() + " over " + std::to_string(place.world_size) +
                    " ranks leaves fewer than 2 pairs per rank");
  auto learner = make_learner(c);
  if (!request.resume) {
    std::ostringstream quiet_log;  // ranks other than 0 load the same files without repeating the report
    for (const auto& [flag, prefix] : {std::pair{"init-rgb", "rgb."}, std::pair{"init-depth", "depth."}}) {
      const auto file = c[flag].get<std::string>();
      if (file.empty()) continue;
      init_trunk_from_file(*learner->encoder(), file, prefix, lead ? std::cerr : quiet_log);
      learner->on_weights_loaded();
    }
  }

  SubsetPairs train_pairs(reader, train);
  SameFramePairs same_frame(train_pairs);
  const auto mode = c["pairs"].get<std::string>();
  const shards::PairSource& source = mode == "augment-only" ? static_cast<const shards::PairSource&>(same_frame)
                                                            : static_cast<const shards::PairSource&>(train_pairs);
  batches::BatchConfig batches;
  batches.batch_size = static_cast<std::size_t>(place.rank_batch);
  batches.rank = place.rank;
  batches.world_size = place.world_size;
  batches.seed = c["seed"].get<std::uint64_t>();
  batches.threads = c["data-threads"].get<int>();
  batches.augment = augment::AugmentConfig::for_mode(mode);
  apply_settings(batches.augment, augment::AugmentConfig::settings(), c);

  // Channels-last training (--channels-last; auto: on CUDA): the weights (the momentum encoder's
  // too) and the views in NHWC. Checkpoints and exports store every tensor contiguous.
  const bool nhwc = trains_channels_last(c, device);
  if (nhwc) set_weights_memory_format(*learner, at::MemoryFormat::ChannelsLast);
  PairTask task(*learner, source, batches, device, nhwc);
  RunnerConfig rc = runner_config(c, run_dir, request.resume, request.quiet, place, device);
  {
    std::ostringstream data, hold;
    data << "data: " << cache.string() << ": " << reader.size() << " pairs from " << videos.size() << " videos; "
         << train.size() << " pairs from " << trained.size() << " videos train, batch " << c["batch"].get<int>() << ", "
         << size << " px views, pairs " << mode << (nhwc ? ", channels-last" : "");
    rc.start_lines.push_back(data.str());
    hold << "holdout: " << held.size() << " of " << videos.size() << " videos (--holdout " << holdout
         << ") for `timclr pretrain eval` (holdout.json)";
    if (holdout > 0 && held.empty()) hold << "; none with one video: pretrain eval needs --shards with other videos";
    rc.start_lines.push_back(hold.str());
  }
  rc.settings_free = resume_free_settings();
  rc.optimizer.kind = c["optimizer"].get<std::string>();
  return Runner(task, rc).run();
}

LoadedRun load_pretrain_run(const fs::path& run_dir) {
  const fs::path config_file = run_dir / "config.json";
  if (!fs::exists(config_file)) throw DataError(run_dir.string() + ": not a pretraining run (no config.json)");
  LoadedRun run;
  run.config = read_json(config_file);
  if (!run.config.contains("learner") || !run.config.contains("learner-options"))
    throw DataError(config_file.string() + ": not a timclr pretrain config");
  run.learner = make_learner(run.config);
  load_checkpoint(checkpoint_path(run_dir), *run.learner);
  return run;
}

}  // namespace timclr::learn
