#include "liblearn/finetune/finetune_job.hpp"
#include "liblearn/core/runtime.hpp"

#include <cmath>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>

#include <torch/torch.h>

#include "libdata/augment/view_transform.hpp"
#include "libdata/batches/detection_batches.hpp"
#include "libdata/core/directory_lock.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/random.hpp"
#include "libdata/core/version.hpp"
#include "libdata/eval/coco_results.hpp"
#include "libdata/eval/pr_plot.hpp"
#include "libdata/shards/detection_shard_reader.hpp"
#include "liblearn/detect/anchors.hpp"
#include "liblearn/detect/yolo_loss.hpp"
#include "liblearn/dist/same_settings.hpp"
#include "liblearn/finetune/detector_eval.hpp"
#include "liblearn/finetune/detector_run.hpp"
#include "liblearn/finetune/finetune_settings.hpp"
#include "liblearn/finetune/run_files.hpp"
#include "liblearn/train/hooks.hpp"
#include "liblearn/train/host_read.hpp"
#include "liblearn/train/iterator_task.hpp"
#include "liblearn/train/job_config.hpp"

namespace timclr::learn {

namespace fs = std::filesystem;
namespace F = torch::nn::functional;

namespace {

// The detector's EMA weights, the job's update hook: one update per optimiser step whose update
// loss scaling did not skip, right after it (before the checkpoint that saves them). The EMA has
// taken one update per step since step 0 (reset there, restored with the checkpoint), so the
// step just taken gives its count.
class EmaHook : public Hook {
 public:
  EmaHook(DetectorState state, double decay, double tau) : state_(std::move(state)), decay_(decay), tau_(tau) {}
  void after_step(LoopState& s) override {
    if (!s.skipped) state_->update_ema(decay_, tau_, s.step);
  }

 private:
  DetectorState state_;
  double decay_, tau_;
};

// Wraps the augmented detection batches for the runner.
class DetectTask : public IteratorTask<batches::DetectionBatchIterator> {
 public:
  DetectTask(DetectorState state, const shards::DetectionSource& source, batches::DetectionBatchConfig batches,
             YoloLossConfig loss, const FinetuneSettings& s, std::uint64_t seed, torch::Device device)
      : IteratorTask(source, std::move(batches)),
        state_(std::move(state)),
        loss_(loss),
        device_(device),
        seed_(seed),
        multi_scale_(s.multi_scale),
        freeze_bn_(s.freeze_bn),
        use_rgb_(state_->model->config().modality != "depth"),
        use_depth_(state_->model->config().modality != "rgb") {
    // --freeze: the frozen children's weights take no gradient (so the runner gives them no
    // optimiser state) and their BN layers stay in eval mode (running statistics as loaded).
    for (const auto& name : frozen_children(s.freeze))
      for (const auto& child : state_->model->named_children())
        if (child.key() == name) {
          for (auto& p : child.value()->parameters()) p.requires_grad_(false);
          for (auto& sub : child.value()->modules())
            if (sub->as<BatchNorm>()) frozen_bn_.push_back(sub);
          frozen_tensors_ += child.value()->parameters().size();
        }
    if (freeze_bn_)
      for (const auto& m : state_->model->mfef_modules())
        for (auto& sub : m->modules())
          if (auto* bn = sub->as<BatchNorm>()) {
            for (auto& p : bn->parameters()) p.requires_grad_(false);
            frozen_bn_.push_back(sub);
          }
  }
  torch::nn::Module& model() override { return *state_; }
  std::size_t frozen_tensors() const { return frozen_tensors_; }
  LossOutput loss(const StepContext& /*ctx*/) override {
    for (auto& bn : frozen_bn_) bn->eval();  // the runner's model.train() turned them back on
    auto& batch = this->batch();
    const auto b = static_cast<std::int64_t>(batch.size());
    const std::int64_t s = batch.image_size;
    auto rgb = stage_to_device(torch::from_blob(batch.rgb, {b, 3, s, s}), device_);
    auto depth = stage_to_device(torch::from_blob(batch.depth, {b, 1, s, s}), device_);
    const auto k = static_cast<std::int64_t>(batch.box_count());
    auto boxes = k > 0 ? torch::from_blob(batch.boxes.data(), {k, 6}).clone() : torch::zeros({0, 6});
    if (multi_scale_ > 0) {
      // A side drawn per (seed, epoch, batch): a resumed run draws the same.
      KeyedRandom rng(hash_keys(seed_, batch.epoch, batch.index, 0x6d73));
      const double f = rng.uniform(1 - multi_scale_, 1 + multi_scale_);
      const auto side = std::max<std::int64_t>(32, static_cast<std::int64_t>(std::llround(s * f / 16.0)) * 16);
      if (side != s) {
        const std::vector<std::int64_t> size{side, side};
        rgb = F::interpolate(rgb, F::InterpolateFuncOptions().size(size).mode(torch::kBilinear).align_corners(false));
        depth = F::interpolate(depth, F::InterpolateFuncOptions().size(size).mode(torch::kNearest));
        boxes.narrow(1, 2, 4).mul_(static_cast<double>(side) / static_cast<double>(s));
      }
    }
    const auto out = state_->model->forward(use_rgb_ ? rgb : torch::Tensor(), use_depth_ ? depth : torch::Tensor());
    const auto l = yolo_loss(out, boxes, state_->model->config().anchors, loss_);
    positives_ = static_cast<double>(l.positives);
    return {l.total, {{"box", l.box}, {"obj", l.obj}, {"cls", l.cls}}};
  }
  std::vector<std::pair<std::string, double>> scalars(const StepContext& /*ctx*/) const override {
    return {{"positives", positives_}};
  }
  std::string unit() const override { return "images"; }
  std::vector<std::string> start_lines() const override { return lines; }
  std::vector<std::string> lines;  // the job's start summary: data, model, init, freezing

 private:
  DetectorState state_;
  YoloLossConfig loss_;
  torch::Device device_;
  std::uint64_t seed_;
  double multi_scale_;
  bool freeze_bn_, use_rgb_, use_depth_;
  std::vector<std::shared_ptr<torch::nn::Module>> frozen_bn_;  // BN layers kept in eval mode (--freeze, --freeze-bn)
  std::size_t frozen_tensors_ = 0;
  double positives_ = 0;
};

void check_shards(const fs::path& dir, bool verify) {
  if (!shards::is_detection_shard_folder(dir))
    throw DataError(dir.string() + ": not a detection-shard folder (a `timclr labels shards` output)");
  if (verify) throw_if_unverified(dir, shards::verify_detection_shards(dir).problems, "shards fail");
}

}  // namespace

nlohmann::json resolve_finetune_config(const nlohmann::json& settings_in) {
  InitSources sources;
  return resolve_finetune_config(settings_in, sources);
}

nlohmann::json resolve_finetune_config(const nlohmann::json& settings_in, InitSources& sources) {
  // --init without --width / --fuse-at: the source's own (an export at width 0.25 would otherwise
  // meet a width-1 detector and fail with a shape mismatch per tensor).
  nlohmann::json settings = settings_in;
  const std::string init = settings.value("init", std::string());
  if (!init.empty() && init != "none" && fs::exists(init)) {
    const InitArchitecture from = sources.architecture(init);
    const auto adopt = [&](const std::string& key, const nlohmann::json& value, const std::string& shown) {
      if (settings.contains(key)) return;
      settings[key] = value;
      std::cerr << "timclr finetune: --" << key << " " << shown << " from " << init << " (give --" << key
                << " to override)\n";
    };
    if (from.width) adopt("width", *from.width, nlohmann::json(*from.width).dump());
    if (from.fuse_at) adopt("fuse-at", block_name(*from.fuse_at), block_name(*from.fuse_at));
  }
  nlohmann::json c = resolve_declared(finetune_options(), settings, "timclr finetune",
                                      {"learner", "categories", "input", "cache", "timclr-version"});
  if (settings.contains("learner") && settings["learner"] != "myolov4")
    throw DataError("a config of learner " + settings["learner"].dump() + " is not a finetune config");
  const FinetuneSettings s = FinetuneSettings::of(c);
  batches::DetectionAugmentConfig augment;
  apply_settings(augment, batches::DetectionAugmentConfig::settings(), c);
  if (s.data.empty()) throw DataError("--data DET_SHARDS is required");
  if (s.out.empty()) throw DataError("--out RUN_DIR is required");
  const int size = augment.size;
  // --size's range (32..4096), --batch, --multi-scale and --ema-tau are checked by their declared
  // ranges in resolve_declared; what no range can say is checked here.
  if (size % 16 != 0) throw DataError("--size must be a multiple of 16");
  if (s.nominal_batch < s.batch) throw DataError("--nominal-batch must be at least --batch");
  const fs::path data = s.data;
  if (!shards::is_detection_shard_folder(data))
    throw DataError(data.string() + ": not a detection-shard folder (a `timclr labels shards` output)");
  const shards::DetectionShardReader reader(data);
  nlohmann::json cats = nlohmann::json::array();
  for (std::size_t k = 0; k < reader.category_ids().size(); ++k)
    cats.push_back({{"id", reader.category_ids()[k]}, {"name", reader.category_names()[k]}});
  if (cats.empty()) throw DataError(data.string() + ": the shards list no category");
  c["categories"] = cats;
  if (c["anchors"].get<std::string>().empty()) {
    // k-means on the training boxes, scaled from the shards' side to the training side.
    const auto sizes = anchor_box_sizes(reader, size);
    if (sizes.size() < 6)
      throw DataError(data.string() + ": " + std::to_string(sizes.size()) +
                      " boxes, too few for k-means anchors: give --anchors");
    c["anchors"] = format_anchors(fit_anchors(sizes, 6, RunnerSettings::of(c).seed).anchors);
  } else {
    parse_anchors(c["anchors"].get<std::string>());
  }
  detector_config(c);  // validates modality, encoding, fuse-at, anchors
  c["learner"] = "myolov4";
  c["input"] = InputSpec().to_json();
  c["cache"] = {{"manifest_digest", file_digest(data / "manifest.json")}};
  c["timclr-version"] = kVersion;
  return c;
}

namespace {

// The --init files of each branch the detector has, read through `sources` (once per file).
void init_branches(DetectorState& state, const FinetuneSettings& s, InitSources& sources, bool lead) {
  std::ostringstream quiet_log;  // ranks other than 0 load the same files without repeating the report
  auto& log = lead ? std::cerr : quiet_log;
  const DetectorConfig& d = state->model->config();
  for (const std::string branch : {"rgb", "depth", "fusion"}) {
    const std::string& file = s.init_of(branch);
    if (file.empty() || file == "none") continue;
    const bool has_branch = (branch == "rgb" && d.modality != "depth") || (branch == "depth" && d.modality != "rgb") ||
                            (branch == "fusion" && d.modality == "rgbd");
    if (!has_branch) continue;
    if (branch == "fusion" && d.fuse_at == Block::c5) {
      // At c5 the detector has no fusion unit (detect/myolov4.hpp): its C3 and C4 joins are new.
      if (!s.init_fusion.empty())
        throw DataError("--init-fusion " + file +
                        ": at --fuse-at c5 the detector has no fusion unit to initialise (its C3 and C4 joins "
                        "start new)");
      log << "init fusion: nothing to take at --fuse-at c5 (the detector's C3 and C4 joins start new)\n";
      continue;
    }
    init_detector_branch(*state->model, sources.tensors(file, log), file, branch, log);
  }
  state->reset_ema();
}

batches::DetectionBatchConfig batch_config(const nlohmann::json& c, const JobPlacement& place,
                                           const RunnerSettings& r) {
  batches::DetectionBatchConfig bc;
  bc.batch_size = static_cast<std::size_t>(place.rank_batch);
  bc.rank = place.rank;
  bc.world_size = place.world_size;
  bc.drop_last = place.world_size > 1;  // every rank the same number of batches
  bc.seed = r.seed;
  bc.threads = r.data_threads;
  apply_settings(bc.augment, batches::DetectionAugmentConfig::settings(), c);
  for (int i = 0; i < 3; ++i) {
    bc.augment.rgb_mean[i] = InputSpec().rgb_mean[i];
    bc.augment.rgb_std[i] = InputSpec().rgb_std[i];
  }
  return bc;
}

YoloLossConfig loss_config(const FinetuneSettings& s) {
  YoloLossConfig lc;
  lc.anchor_iou = s.anchor_iou;
  lc.neighbour_cells = s.neighbour_cells;
  lc.box_weight = s.box_weight;
  lc.obj_weight = s.obj_weight;
  lc.cls_weight = s.cls_weight;
  lc.loss_scale = static_cast<double>(s.batch * s.accumulate());
  return lc;
}

// The job's lines of the start summary: the data, the validation, the init and what is frozen.
std::vector<std::string> start_lines(const FinetuneSettings& s, const shards::DetectionShardReader& reader,
                                     const DetectorConfig& d, int size, bool nhwc, std::size_t frozen_tensors) {
  std::vector<std::string> lines;
  std::ostringstream data_line;
  const auto categories = reader.category_ids().size();
  data_line << "data: " << s.data << ": " << reader.size() << " images, " << categories
            << (categories == 1 ? " category" : " categories") << "; batch " << s.batch << " x " << s.accumulate()
            << " accumulated (nominal " << s.batch * s.accumulate() << "), " << size << " px, modality " << d.modality
            << (nhwc ? ", channels-last" : "");
  lines.push_back(data_line.str());
  if (!s.val.empty())
    lines.push_back(
        "val: " + s.val +
        (s.val_every > 0 ? ", every " + std::to_string(s.val_every) + " steps and at the end" : ", at the end") +
        " (val-metrics.json, val.jsonl)");
  lines.push_back("init: " + (s.init.empty() || s.init == "none" ? std::string("from scratch") : s.init));
  if (s.freeze != "none") {
    std::string names;
    for (const auto& n : frozen_children(s.freeze)) names += (names.empty() ? "" : ", ") + n;
    lines.push_back("freeze " + s.freeze + ": " + names + " fixed (" + std::to_string(frozen_tensors) +
                    " weight tensors, BN in eval mode); the rest trains");
  }
  return lines;
}

// --val: the EMA model of the step just checkpointed, scored with COCO AP on the val shards.
class Validation {
 public:
  Validation(const fs::path& val, fs::path run_dir, torch::Device device)
      : val_(val),
        reader_(val),
        evaluator_(shard_ground_truth(reader_)),
        run_dir_(std::move(run_dir)),
        device_(device) {}
  nlohmann::json operator()(std::int64_t step) {
    const auto run = load_detector_run(run_dir_, /*fold_bn=*/true, device_);
    const auto metrics = evaluator_.evaluate(predict_shards(run, reader_, NmsConfig::evaluation()));
    auto json = eval::metrics_json(metrics);
    json["step"] = step;
    write_json_atomic(run_dir_ / kValMetricsFile, json);
    last_ = metrics;
    std::cerr << "val " << val_.string() << " at step " << step << ": AP " << std::setprecision(3) << metrics.stats[0]
              << ", AP50 " << metrics.stats[1] << "\n";
    return nlohmann::json{{"AP", metrics.stats[0]}, {"AP50", metrics.stats[1]}};
  }
  const std::optional<eval::CocoMetrics>& last() const { return last_; }

 private:
  fs::path val_;
  shards::DetectionShardReader reader_;
  eval::CocoEvaluator evaluator_;
  fs::path run_dir_;
  torch::Device device_;
  std::optional<eval::CocoMetrics> last_;
};

}  // namespace

RunSummary run_finetune(const FinetuneRequest& request) {
  InitSources init_sources;  // each --init file read once, for its architecture and every branch
  const nlohmann::json c = resolve_finetune_config(request.settings, init_sources);
  const FinetuneSettings s = FinetuneSettings::of(c);
  const RunnerSettings r = RunnerSettings::of(c);
  const fs::path run_dir = s.out;
  const bool lead = request.launch.rank == 0;
  std::optional<DirectoryLock> lock;
  const auto before = resume_defaults({&finetune_options()});  // settings added since runs began
  claim_run_directory(lock, run_dir, "finetune", lead, request.resume, c, finetune_resume_free(), before);
  check_shards(s.data, r.verify);
  if (!s.val.empty()) check_shards(s.val, r.verify);
  const shards::DetectionShardReader reader(s.data);
  if (reader.size() < static_cast<std::size_t>(s.batch))
    throw DataError(s.data + ": " + std::to_string(reader.size()) + " images, fewer than one --batch");
  if (lead) {
    fs::create_directories(run_dir);
    if (!request.resume) write_json_atomic(run_dir / "config.json", c);
  }
  set_threads(r.threads);
  const auto device = select_device(r.device, request.launch.local_rank, r.deterministic);
  const auto place = place_job(request.launch, device, s.batch);
  if (place.group) dist::check_same_settings(*place.group, c, rank_free_settings(), device);

  torch::manual_seed(r.seed);
  DetectorState state(detector_config(c));
  if (!request.resume) init_branches(state, s, init_sources, lead);
  state->to(device);
  // Channels-last training (--channels-last; auto: on CUDA). The checkpoint and the export store
  // every tensor contiguous, so a run's files do not depend on the layout it trained in.
  const bool nhwc = trains_channels_last(c, device);
  if (nhwc)
    for (auto* m : {&state->model, &state->ema}) (*m)->set_memory_format(at::MemoryFormat::ChannelsLast);
  const auto bc = batch_config(c, place, r);
  const DetectorConfig& detector = state->model->config();
  DetectTask task(state, reader, bc, loss_config(s), s, r.seed, device);
  RunnerConfig rc = runner_config(c, s.schedule(), run_dir, request.resume, request.quiet, place, device);
  rc.settings_free = finetune_resume_free();
  rc.settings_before = before;
  rc.optimizer.kind = "sgd";
  rc.optimizer.momentum = s.momentum;
  rc.optimizer.nesterov = true;
  rc.accumulate = s.accumulate();
  task.lines = start_lines(s, reader, detector, bc.augment.size, nhwc, task.frozen_tensors());
  Runner runner(task, rc);
  runner.add_hook(std::make_unique<WarmupCosineHook>(rc.lr), HookSlot::update);
  runner.add_hook(std::make_unique<EmaHook>(state, s.ema_decay, s.ema_tau), HookSlot::update);
  std::optional<Validation> validation;
  if (!s.val.empty()) {
    validation.emplace(s.val, run_dir, device);
    runner.add_hook(
        std::make_unique<ValidationHook>([&](std::int64_t step) { return (*validation)(step); }, s.val_every, run_dir,
                                         writes_outputs(rc), active_group(rc), device),
        HookSlot::scored);
  }
  const auto summary = runner.run();
  if (validation && validation->last() && !request.quiet)
    std::cout << "val " << s.val << ":\n" << eval::coco_summary(*validation->last());
  return summary;
}

}  // namespace timclr::learn
