#include "liblearn/pretrain/pretrain_job.hpp"
#include "liblearn/core/runtime.hpp"

#include <algorithm>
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
#include "liblearn/pretrain/pretrain_settings.hpp"
#include "liblearn/train/checkpoint.hpp"
#include "liblearn/train/hooks.hpp"
#include "liblearn/train/host_read.hpp"
#include "liblearn/train/iterator_task.hpp"
#include "liblearn/train/job_config.hpp"

namespace timclr::learn {

namespace fs = std::filesystem;

const std::vector<OptionDecl>& pretrain_options() {
  static const std::vector<OptionDecl> options = [] {
    // The job's own rows (PretrainSettings), with --size and --crop-min, declared by the view recipe
    // that consumes them, after --batch; then the runner's.
    const auto own = declarations(PretrainSettings::settings());
    const auto after_batch =
        std::find_if(own.begin(), own.end(), [](const OptionDecl& d) { return d.name == "batch"; }) + 1;
    auto head = merge_options({own.begin(), after_batch}, declarations(augment::AugmentConfig::settings()));
    return merge_options(merge_options(head, {after_batch, own.end()}), runner_options());
  }();
  return options;
}

const std::set<std::string>& resume_free_settings() {
  static const std::set<std::string> free = runner_resume_free();
  return free;
}

namespace {

// LARS and SGD: MoCo v3's ResNet rule. AdamW: 1e-3 at batch 32, the rate the studies measured
// learning on a CPU in a few hundred steps (studies/results/README.md), scaled linearly.
double default_lr(const PretrainSettings& s) {
  const auto b = static_cast<double>(s.batch);
  return s.optimizer == "adamw" ? 1e-3 * b / 32.0 : 0.6 * b / 256.0;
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
  std::string unit() const override { return "pairs"; }
  std::vector<std::string> start_lines() const override { return lines; }
  std::vector<std::string> lines;  // the job's start summary: data, holdout, views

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
  PretrainSettings s = PretrainSettings::of(c);
  const auto& info = find_learner(s.learner);
  c["learner-options"] = resolve_options(info, settings.value("learner-options", nlohmann::json::object()));
  if (s.shards.empty()) throw DataError("--shards CACHE is required");
  if (s.out.empty()) throw DataError("--out RUN_DIR is required");
  // --batch (at least 2), --size (32..4096) and --holdout ([0, 1)) are checked by their declared
  // ranges in resolve_declared. "auto" and 0 are made concrete, and config.json records them.
  if (s.optimizer == "auto") c["optimizer"] = s.optimizer = RunnerSettings::of(c).device == "cuda" ? "lars" : "adamw";
  if (s.lr == 0) c["lr"] = default_lr(s);
  const fs::path cache = s.shards;
  if (!fs::exists(cache / shards::kManifestName))
    throw DataError(cache.string() + ": not a pair cache (no manifest.json)");
  c["cache"] = {{"manifest_digest", file_digest(cache / shards::kManifestName)}};
  c["timclr-version"] = kVersion;
  return c;
}

std::shared_ptr<Learner> make_learner(const nlohmann::json& config) {
  torch::manual_seed(RunnerSettings::of(config).seed);
  const auto& info = find_learner(PretrainSettings::of(config).learner);
  return info.make(resolve_options(info, config.at("learner-options")));
}

LoadReport init_trunk_from_file(RgbdEncoderImpl& encoder, const fs::path& file, const std::string& prefix,
                                std::ostream& log) {
  const auto dict = read_state_dict(file);
  for (const auto& note : dict.notes) log << file.string() << ": " << note << "\n";
  return load_branch(encoder, dict, file.string(), {prefix.substr(0, prefix.size() - 1), {prefix}}, log,
                     "another --width? a ResNet other than 18?");
}

namespace {

// The cache's videos split by --holdout: held-out videos never reach training.
struct HoldoutSplit {
  std::vector<std::size_t> train;  // pair indices
  std::set<std::string> videos, trained, held;
};

HoldoutSplit split_videos(const shards::ShardReader& reader, double holdout) {
  HoldoutSplit h;
  for (std::size_t i = 0; i < reader.size(); ++i) h.videos.insert(reader.meta(i).sample);
  const auto held = held_out_videos(h.videos, holdout);
  h.held = {held.begin(), held.end()};
  for (std::size_t i = 0; i < reader.size(); ++i) {
    const auto& sample = reader.meta(i).sample;
    if (h.held.count(sample) == 0) {
      h.train.push_back(i);
      h.trained.insert(sample);
    }
  }
  return h;
}

// A cache that holds pairs whose frames hold views of --size.
void check_frames(const fs::path& cache, const shards::ShardReader& reader, int size) {
  if (reader.size() == 0) throw DataError(cache.string() + ": the cache holds no pairs");
  const auto first = reader.read(0);
  const int side = std::min(first.rgb[0].rows, first.rgb[0].cols);
  if (size > side)
    throw DataError("--size " + std::to_string(size) + " is larger than the cache's frames (" +
                    std::to_string(first.rgb[0].cols) + "x" + std::to_string(first.rgb[0].rows) +
                    "): rebuild the cache with a larger --size or train smaller views");
}

void init_trunks(Learner& learner, const PretrainSettings& s, bool lead) {
  std::ostringstream quiet_log;  // ranks other than 0 load the same files without repeating the report
  for (const auto& [file, prefix] : {std::pair{s.init_rgb, "rgb."}, std::pair{s.init_depth, "depth."}}) {
    if (file.empty()) continue;
    init_trunk_from_file(*learner.encoder(), file, prefix, lead ? std::cerr : quiet_log);
    learner.on_weights_loaded();
  }
}

std::vector<std::string> start_lines(const PretrainSettings& s, const shards::ShardReader& reader,
                                     const HoldoutSplit& h, int size, bool nhwc) {
  std::ostringstream data, hold;
  data << "data: " << s.shards << ": " << reader.size() << " pairs from " << h.videos.size() << " videos; "
       << h.train.size() << " pairs from " << h.trained.size() << " videos train, batch " << s.batch << ", " << size
       << " px views, pairs " << s.pairs << (nhwc ? ", channels-last" : "");
  hold << "holdout: " << h.held.size() << " of " << h.videos.size() << " videos (--holdout " << s.holdout
       << ") for `timclr pretrain eval` (holdout.json)";
  if (s.holdout > 0 && h.held.empty()) hold << "; none with one video: pretrain eval needs --shards with other videos";
  return {data.str(), hold.str()};
}

}  // namespace

RunSummary run_pretrain(const PretrainRequest& request) {
  nlohmann::json c = resolve_pretrain_config(request.settings);
  const PretrainSettings s = PretrainSettings::of(c);
  const RunnerSettings r = RunnerSettings::of(c);
  const fs::path run_dir = s.out;
  const bool lead = request.launch.rank == 0;
  std::optional<DirectoryLock> lock;
  // The settings added since runs began, at their old meanings: the job's and its learner's.
  const auto before = resume_defaults({&pretrain_options(), &find_learner(s.learner).options});
  claim_run_directory(lock, run_dir, "pretrain", lead, request.resume, c, resume_free_settings(), before);
  augment::AugmentConfig views = augment::AugmentConfig::for_mode(s.pairs);
  apply_settings(views, augment::AugmentConfig::settings(), c);
  if (r.verify) throw_if_unverified(s.shards, shards::verify_cache(s.shards).problems, "cache fails");
  shards::ShardReader reader(s.shards);
  check_frames(s.shards, reader, views.size);
  const HoldoutSplit h = split_videos(reader, s.holdout);
  if (h.train.size() < static_cast<std::size_t>(s.batch))
    throw DataError("only " + std::to_string(h.train.size()) + " training pairs (after holding out " +
                    std::to_string(h.held.size()) + " videos): fewer than one --batch");
  if (lead) {
    fs::create_directories(run_dir);
    if (!request.resume) write_json_atomic(run_dir / "config.json", c);
    write_json_atomic(run_dir / "holdout.json", {{"fraction", s.holdout},
                                                 {"held_out_samples", h.held},
                                                 {"trained_samples", h.trained},
                                                 {"training_pairs", h.train.size()}});
  }
  set_threads(r.threads);
  const auto device = select_device(r.device, request.launch.local_rank, r.deterministic);
  const auto place = place_job(request.launch, device, s.batch);
  if (place.group) dist::check_same_settings(*place.group, c, rank_free_settings(), device);
  if (place.rank_batch < 2)
    throw DataError("--batch " + std::to_string(s.batch) + " over " + std::to_string(place.world_size) +
                    " ranks leaves fewer than 2 pairs per rank");
  auto learner = make_learner(c);
  if (!request.resume) init_trunks(*learner, s, lead);

  SubsetPairs train_pairs(reader, h.train);
  SameFramePairs same_frame(train_pairs);
  const shards::PairSource& source = s.pairs == "augment-only" ? static_cast<const shards::PairSource&>(same_frame)
                                                               : static_cast<const shards::PairSource&>(train_pairs);
  batches::BatchConfig batches;
  batches.batch_size = static_cast<std::size_t>(place.rank_batch);
  batches.rank = place.rank;
  batches.world_size = place.world_size;
  batches.seed = r.seed;
  batches.threads = r.data_threads;
  batches.augment = views;

  // Channels-last training (--channels-last; auto: on CUDA): the weights (the momentum encoder's
  // too) and the views in NHWC. Checkpoints and exports store every tensor contiguous.
  const bool nhwc = trains_channels_last(c, device);
  if (nhwc) set_weights_memory_format(*learner, at::MemoryFormat::ChannelsLast);
  PairTask task(*learner, source, batches, device, nhwc);
  task.lines = start_lines(s, reader, h, views.size, nhwc);
  RunnerConfig rc = runner_config(c, s.schedule(), run_dir, request.resume, request.quiet, place, device);
  rc.settings_free = resume_free_settings();
  rc.settings_before = before;
  rc.optimizer.kind = s.optimizer;
  Runner runner(task, rc);
  runner.add_hook(std::make_unique<WarmupCosineHook>(rc.lr), HookSlot::update);
  return runner.run();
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
