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
#include "liblearn/finetune/run_files.hpp"
#include "liblearn/train/host_read.hpp"
#include "liblearn/train/iterator_task.hpp"
#include "liblearn/train/job_config.hpp"

namespace timclr::learn {

namespace fs = std::filesystem;
namespace F = torch::nn::functional;

namespace {

// Wraps the augmented detection batches for the runner.
class DetectTask : public IteratorTask<batches::DetectionBatchIterator> {
 public:
  DetectTask(DetectorState state, const shards::DetectionSource& source, batches::DetectionBatchConfig batches,
             YoloLossConfig loss, const nlohmann::json& c, torch::Device device)
      : IteratorTask(source, std::move(batches)),
        state_(std::move(state)),
        loss_(loss),
        device_(device),
        seed_(c["seed"].get<std::uint64_t>()),
        multi_scale_(c["multi-scale"].get<double>()),
        ema_decay_(c["ema-decay"].get<double>()),
        ema_tau_(c["ema-tau"].get<double>()),
        freeze_bn_(c["freeze-bn"].get<bool>()),
        use_rgb_(c["modality"] != "depth"),
        use_depth_(c["modality"] != "rgb") {
    // --freeze: the frozen children's weights take no gradient (so the runner gives them no
    // optimiser state) and their BN layers stay in eval mode (running statistics as loaded).
    for (const auto& name : frozen_children(c.value("freeze", std::string("none"))))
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
  // The EMA has taken one update per optimiser step since step 0 (reset there, restored with
  // the checkpoint), so the step just taken gives its count.
  void after_step(const StepContext& ctx) override { state_->update_ema(ema_decay_, ema_tau_, ctx.step + 1); }
  std::vector<std::pair<std::string, double>> scalars(const StepContext& /*ctx*/) const override {
    return {{"positives", positives_}};
  }

 private:
  DetectorState state_;
  YoloLossConfig loss_;
  torch::Device device_;
  std::uint64_t seed_;
  double multi_scale_, ema_decay_, ema_tau_;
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
    const auto from = sources.architecture(init);
    for (const auto& [key, value] : from.items())
      if (!settings.contains(key)) {
        settings[key] = value;
        std::cerr << "timclr finetune: --" << key << " "
                  << (value.is_string() ? value.get<std::string>() : value.dump()) << " from " << init << " (give --"
                  << key << " to override)\n";
      }
  }
  nlohmann::json c = resolve_declared(finetune_options(), settings, "timclr finetune",
                                      {"learner", "categories", "input", "cache", "timclr-version"});
  if (settings.contains("learner") && settings["learner"] != "myolov4")
    throw DataError("a config of learner " + settings["learner"].dump() + " is not a finetune config");
  if (c["data"].get<std::string>().empty()) throw DataError("--data DET_SHARDS is required");
  if (c["out"].get<std::string>().empty()) throw DataError("--out RUN_DIR is required");
  const auto size = c["size"].get<std::int64_t>();
  // --size's range (32..4096), --batch, --multi-scale and --ema-tau are checked by their declared
  // ranges in resolve_declared; what no range can say is checked here.
  if (size % 16 != 0) throw DataError("--size must be a multiple of 16");
  if (c["nominal-batch"].get<std::int64_t>() < c["batch"].get<std::int64_t>())
    throw DataError("--nominal-batch must be at least --batch");
  const fs::path data = c["data"].get<std::string>();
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
    const auto sizes = anchor_box_sizes(reader, static_cast<int>(size));
    if (sizes.size() < 6)
      throw DataError(data.string() + ": " + std::to_string(sizes.size()) +
                      " boxes, too few for k-means anchors: give --anchors");
    c["anchors"] = format_anchors(fit_anchors(sizes, 6, c["seed"].get<std::uint64_t>()).anchors);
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

RunSummary run_finetune(const FinetuneRequest& request) {
  InitSources init_sources;  // each --init file read once, for its architecture and every branch
  const nlohmann::json c = resolve_finetune_config(request.settings, init_sources);
  const fs::path run_dir = c["out"].get<std::string>();
  // Rank 0 owns the run directory; the other ranks of a data-parallel run only read it.
  const bool lead = request.launch.rank == 0;
  std::optional<DirectoryLock> lock;
  if (lead) {
    lock.emplace(run_dir, "finetune");
    const auto saved = check_run_directory(run_dir, request.resume);
    if (request.resume) check_resume_settings(run_dir, saved, c, finetune_resume_free());
  }
  const fs::path data = c["data"].get<std::string>();
  check_shards(data, c["verify"].get<bool>());
  const fs::path val = c["val"].get<std::string>();
  if (!val.empty()) check_shards(val, c["verify"].get<bool>());
  const shards::DetectionShardReader reader(data);
  const auto batch = c["batch"].get<std::int64_t>();
  if (reader.size() < static_cast<std::size_t>(batch))
    throw DataError(data.string() + ": " + std::to_string(reader.size()) + " images, fewer than one --batch");

  if (lead) {
    fs::create_directories(run_dir);
    if (!request.resume) write_json_atomic(run_dir / "config.json", c);
  }
  set_threads(c["threads"].get<int>());
  const auto device =
      select_device(c["device"].get<std::string>(), request.launch.local_rank, c["deterministic"].get<bool>());
  const auto place = place_job(request.launch, device, batch);
  if (place.group) dist::check_same_settings(*place.group, c, rank_free_settings(), device);

  torch::manual_seed(c["seed"].get<std::uint64_t>());
  DetectorState state(detector_config(c));
  if (!request.resume) {
    std::ostringstream quiet_log;  // ranks other than 0 load the same files without repeating the report
    const std::string all = c["init"].get<std::string>();
    for (const auto* branch : {"rgb", "depth", "fusion"}) {
      std::string file = c[std::string("init-") + branch].get<std::string>();
      if (file.empty()) file = all;
      if (file.empty() || file == "none") continue;
      const bool has_branch = (std::string(branch) == "rgb" && c["modality"] != "depth") ||
                              (std::string(branch) == "depth" && c["modality"] != "rgb") ||
                              (std::string(branch) == "fusion" && c["modality"] == "rgbd");
      if (!has_branch) continue;
      if (std::string(branch) == "fusion" && state->model->config().fuse_at == Block::c5) {
        // At c5 the detector has no fusion unit (detect/myolov4.hpp): its C3 and C4 joins are new.
        if (!c["init-fusion"].get<std::string>().empty())
          throw DataError("--init-fusion " + file +
                          ": at --fuse-at c5 the detector has no fusion unit to initialise (its C3 and C4 joins "
                          "start new)");
        (lead ? std::cerr : quiet_log) << "init fusion: nothing to take at --fuse-at c5 (the detector's C3 and C4 "
                                          "joins start new)\n";
        continue;
      }
      auto& log = lead ? std::cerr : quiet_log;
      init_detector_branch(*state->model, init_sources.tensors(file, log), file, branch, log);
    }
    state->reset_ema();
  }
  state->to(device);
  // Channels-last training (--channels-last; auto: on CUDA). The checkpoint and the export store
  // every tensor contiguous, so a run's files do not depend on the layout it trained in.
  const bool nhwc = trains_channels_last(c, device);
  if (nhwc)
    for (auto* m : {&state->model, &state->ema}) (*m)->set_memory_format(at::MemoryFormat::ChannelsLast);

  batches::DetectionBatchConfig bc;
  bc.batch_size = static_cast<std::size_t>(place.rank_batch);
  bc.rank = place.rank;
  bc.world_size = place.world_size;
  bc.drop_last = place.world_size > 1;  // every rank the same number of batches
  bc.seed = c["seed"].get<std::uint64_t>();
  bc.threads = c["data-threads"].get<int>();
  apply_settings(bc.augment, batches::DetectionAugmentConfig::settings(), c);
  for (int i = 0; i < 3; ++i) {
    bc.augment.rgb_mean[i] = InputSpec().rgb_mean[i];
    bc.augment.rgb_std[i] = InputSpec().rgb_std[i];
  }
  const auto accumulate =
      std::max<std::int64_t>(1, std::llround(c["nominal-batch"].get<double>() / static_cast<double>(batch)));
  YoloLossConfig lc;
  lc.anchor_iou = c["anchor-iou"].get<double>();
  lc.neighbour_cells = c["neighbour-cells"].get<bool>();
  lc.box_weight = c["box-weight"].get<double>();
  lc.obj_weight = c["obj-weight"].get<double>();
  lc.cls_weight = c["cls-weight"].get<double>();
  lc.loss_scale = static_cast<double>(batch * accumulate);

  DetectTask task(state, reader, bc, lc, c, device);
  RunnerConfig rc = runner_config(c, run_dir, request.resume, request.quiet, place, device);
  rc.settings_free = finetune_resume_free();
  rc.optimizer.kind = "sgd";
  rc.optimizer.momentum = c["momentum"].get<double>();
  rc.optimizer.nesterov = true;
  rc.accumulate = accumulate;
  rc.unit = "images";
  {
    std::ostringstream data_line;
    data_line << "data: " << data.string() << ": " << reader.size() << " images, " << reader.category_ids().size()
              << (reader.category_ids().size() == 1 ? " category" : " categories") << "; batch " << batch << " x "
              << accumulate << " accumulated (nominal " << batch * accumulate << "), " << c["size"].get<int>()
              << " px, modality " << c["modality"].get<std::string>() << (nhwc ? ", channels-last" : "");
    rc.start_lines.push_back(data_line.str());
    if (!val.empty())
      rc.start_lines.push_back("val: " + val.string() +
                               (c["val-every"].get<std::int64_t>() > 0
                                    ? ", every " + c["val-every"].dump() + " steps and at the end"
                                    : ", at the end") +
                               " (val-metrics.json, val.jsonl)");
    const auto init_text = c["init"].get<std::string>();
    rc.start_lines.push_back("init: " +
                             (init_text.empty() || init_text == "none" ? std::string("from scratch") : init_text));
    const auto freeze = c["freeze"].get<std::string>();
    if (freeze != "none") {
      std::string names;
      for (const auto& n : frozen_children(freeze)) names += (names.empty() ? "" : ", ") + n;
      rc.start_lines.push_back("freeze " + freeze + ": " + names + " fixed (" + std::to_string(task.frozen_tensors()) +
                               " weight tensors, BN in eval mode); the rest trains");
    }
  }
  std::optional<shards::DetectionShardReader> val_reader;
  std::optional<eval::CocoEvaluator> evaluator;
  std::optional<eval::CocoMetrics> last_val;
  if (!val.empty()) {
    val_reader.emplace(val);
    evaluator.emplace(shard_ground_truth(*val_reader));
    rc.validate_every = c["val-every"].get<std::int64_t>();
    rc.validate = [&](std::int64_t step) {
      const auto run = load_detector_run(run_dir, /*fold_bn=*/true, device);
      const auto metrics = evaluator->evaluate(predict_shards(run, *val_reader, NmsConfig::evaluation()));
      auto json = eval::metrics_json(metrics);
      json["step"] = step;
      write_json_atomic(run_dir / kValMetricsFile, json);
      last_val = metrics;
      std::cerr << "val " << val.string() << " at step " << step << ": AP " << std::setprecision(3) << metrics.stats[0]
                << ", AP50 " << metrics.stats[1] << "\n";
      return nlohmann::json{{"AP", metrics.stats[0]}, {"AP50", metrics.stats[1]}};
    };
  }
  const auto summary = Runner(task, rc).run();
  if (last_val && !request.quiet) std::cout << "val " << val.string() << ":\n" << eval::coco_summary(*last_val);
  return summary;
}

}  // namespace timclr::learn
