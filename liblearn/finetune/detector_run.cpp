#include "liblearn/finetune/detector_run.hpp"

#include <cmath>
#include <iostream>
#include <sstream>

#include "libdata/batches/detection_augment.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/shards/detection_shard_reader.hpp"
#include "liblearn/detect/nms.hpp"
#include "liblearn/finetune/finetune_settings.hpp"
#include "liblearn/train/checkpoint.hpp"
#include "liblearn/train/job_config.hpp"
#include "liblearn/train/runner.hpp"

namespace timclr::learn {

namespace fs = std::filesystem;

std::vector<std::array<float, 2>> anchor_box_sizes(const shards::DetectionShardReader& reader, int size) {
  std::vector<std::array<float, 2>> sizes;
  const double f = static_cast<double>(size) / reader.image_size();
  for (std::size_t i = 0; i < reader.size(); ++i) {
    const auto labels = reader.read_labels(i);
    for (std::size_t k = 0; k < labels.boxes.size(); ++k) {
      const auto& b = labels.boxes[k];
      if (labels.crowd[k] == 0 && b[2] > 0 && b[3] > 0)
        sizes.push_back({static_cast<float>(b[2] * f), static_cast<float>(b[3] * f)});
    }
  }
  return sizes;
}

const std::vector<OptionDecl>& finetune_options() {
  // The model's options are declared once, beside the model (detect/myolov4.hpp).
  // The job's own rows are FinetuneSettings' (finetune_settings.hpp).
  static const std::vector<OptionDecl> options =
      merge_options(detector_options(), declarations(FinetuneSettings::settings()));
  // --size, --mosaic, --flip, ...: declared by the augmentation that consumes them.
  static const std::vector<OptionDecl> with_runner =
      merge_options(merge_options(merge_options(options, declarations(batches::DetectionAugmentConfig::settings())),
                                  runner_options()),
                    {{"checkpoint-every", 50, "optimiser steps between checkpoints", at_least(1)}});
  return with_runner;
}

const std::set<std::string>& finetune_resume_free() {
  static const std::set<std::string> free = [] {
    auto s = runner_resume_free();
    s.insert("val");
    s.insert("val-every");
    return s;
  }();
  return free;
}

std::vector<std::array<float, 2>> parse_anchors(const std::string& text) {
  std::vector<float> v;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    std::size_t used = 0;
    float f = 0;
    try {
      f = std::stof(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || !(f > 0) || !std::isfinite(f))
      throw DataError("--anchors '" + text + "': '" + item + "' is not a positive number");
    v.push_back(f);
  }
  if (v.size() != 2 * kAnchorsPerScale * kDetectionScales)
    throw DataError("--anchors '" + text + "': expected 12 numbers (6 anchors w,h), got " + std::to_string(v.size()));
  std::vector<std::array<float, 2>> out;
  for (std::size_t i = 0; i < v.size(); i += 2) out.push_back({v[i], v[i + 1]});
  return out;
}

std::string format_anchors(const std::vector<std::array<float, 2>>& anchors) {
  std::ostringstream out;
  out.precision(5);
  for (std::size_t i = 0; i < anchors.size(); ++i) out << (i ? "," : "") << anchors[i][0] << "," << anchors[i][1];
  return out.str();
}

DetectorConfig detector_config(const nlohmann::json& c) {
  DetectorConfig d;
  apply_settings(d, DetectorConfig::settings(), c);
  d.classes = static_cast<std::int64_t>(c.at("categories").size());
  d.anchors = parse_anchors(c.at("anchors").get<std::string>());
  d.prior_size = c.at("size").get<std::int64_t>();
  validate(d);
  return d;
}

DetectorStateImpl::DetectorStateImpl(const DetectorConfig& config) {
  model = register_module("model", MYoloV4(config));
  ema = register_module("ema", MYoloV4(config));
  for (auto& p : ema->parameters()) p.requires_grad_(false);
  updates = register_buffer("ema_updates", torch::zeros({}, torch::kLong));
  reset_ema();
}

void DetectorStateImpl::reset_ema() {
  torch::NoGradGuard no_grad;
  const auto from = named_state(*model), to = named_state(*ema);
  for (const auto& [name, t] : to) t.copy_(from.at(name));
  updates.zero_();
}

void DetectorStateImpl::update_ema(double decay, double tau, std::int64_t count) {
  torch::NoGradGuard no_grad;
  updates.fill_(count);  // from the host: no device read per step
  const double d = decay * (1 - std::exp(-static_cast<double>(count) / tau));
  const auto from = named_state(*model), to = named_state(*ema);
  for (const auto& [name, t] : to) {
    const auto& m = from.at(name);
    if (t.is_floating_point())
      t.mul_(d).add_(m.detach(), 1 - d);
    else
      t.copy_(m);
  }
}

DetectorRun load_detector_run(const fs::path& run_dir, bool fold_bn, torch::Device device) {
  const fs::path config_file = run_dir / "config.json";
  if (!fs::exists(config_file)) throw DataError(run_dir.string() + ": not a finetune run (no config.json)");
  DetectorRun run;
  run.config = read_json(config_file);
  const auto learner = run.config.value("learner", std::string());
  if (learner != "myolov4")
    throw DataError(run_dir.string() + ": a run of learner '" + learner +
                    "', not a MYOLOv4 detector (timclr finetune writes those; a pretraining run is used through "
                    "`timclr pretrain export` and finetune --init)");
  if (!fs::exists(checkpoint_path(run_dir))) throw DataError(run_dir.string() + ": no checkpoint.pt (not trained yet)");
  DetectorState state(detector_config(run.config));
  load_checkpoint(checkpoint_path(run_dir), *state);
  run.model = state->ema;
  run.model->eval();
  run.model->to(device);
  if (fold_bn) {
    fold_batch_norms(*run.model);
    // Channels-last where it is faster even one image at a time (detect; eval batches 8).
    if (device.is_cpu() && run.model->channels_last_pays(1, run.config.at("size").get<int>()))
      run.model->set_memory_format(at::MemoryFormat::ChannelsLast);
  }
  for (const auto& c : run.config.at("categories")) {
    run.category_ids.push_back(c.at("id").get<int>());
    run.category_names.push_back(c.at("name").get<std::string>());
  }
  run.size = run.config.at("size").get<int>();
  try {
    run.input = InputSpec::from_json(run.config.value("input", nlohmann::json()));
  } catch (const DataError& e) {
    throw DataError((run_dir / "config.json").string() + ": " + e.what());
  }
  return run;
}

nlohmann::json detector_metadata(const DetectorConfig& c, int size, const std::vector<int>& category_ids,
                                 const std::vector<std::string>& category_names, const InputSpec& input) {
  nlohmann::json anchors = nlohmann::json::array();
  for (const auto& a : c.anchors) anchors.push_back({a[0], a[1]});
  const auto preset = [](const NmsConfig& n) {
    return nlohmann::json{{"score_threshold", n.score_threshold},
                          {"iou_threshold", n.iou_threshold},
                          {"max_detections", n.max_detections},
                          {"pre_nms", n.pre_nms}};
  };
  return {{"format", "timclr-detector"},
          {"format_version", deploy::kDetectorFormatVersion},
          {"learner", "myolov4"},
          {"modality", c.modality},
          {"depth-encoding", c.depth_encoding},
          {"fuse-at", block_name(c.fuse_at)},
          {"width", c.width},
          {"size", size},
          {"anchors", anchors},
          {"anchors_per_scale", kAnchorsPerScale},
          {"strides", kDetectionStrides},
          {"categories", {{"ids", category_ids}, {"names", category_names}}},
          {"input", input.to_json()},
          {"output",
           {{"maps",
             "per stride s (8, then 16): [B, 3, size / s, size / s, 5 + classes] logits (tx, ty, tw, th, "
             "objectness, classes); the ONNX graph gives each as the head's [B, 3 * (5 + classes), H, W]"},
            {"decode",
             "centre = (2 sigmoid(t_xy) - 0.5 + cell) * stride, size = (2 sigmoid(t_wh))^2 * anchor, objectness and "
             "class probabilities sigmoid; anchors[3 s + a] belong to stride index s"},
            {"score", "objectness * class probability; every (box, class) above the score threshold is a candidate"},
            {"nms",
             "per class, torchvision's rule (suppress IoU > iou_threshold), the pre_nms best candidates by "
             "score first, then the max_detections best kept"}}},
          {"nms", {{"evaluation", preset(NmsConfig::evaluation())}, {"detection", preset(NmsConfig::detection())}}}};
}

StateDict detector_export(MYoloV4Impl& model, int size, const std::vector<int>& category_ids,
                          const std::vector<std::string>& category_names, const InputSpec& input) {
  StateDict dict;
  dict.tensors = named_state(model);
  dict.metadata = detector_metadata(model.config(), size, category_ids, category_names, input);
  return dict;
}

DetectorConfig detector_config_of_export(const nlohmann::json& metadata, const std::string& file) {
  const auto m = deploy::ExportMetadata::from_json(metadata, file);
  DetectorConfig d;
  d.modality = m.modality;
  d.depth_encoding = m.depth_encoding;
  const auto* width = deploy::recorded_setting(metadata, "width");
  const auto* fuse_at = deploy::recorded_setting(metadata, "fuse-at");
  if (width == nullptr || !width->is_number()) throw DataError(file + ": metadata width: expected a number");
  if (fuse_at == nullptr || !fuse_at->is_string()) throw DataError(file + ": metadata fuse-at: expected c3, c4 or c5");
  d.width = width->get<double>();
  d.fuse_at = parse_block(fuse_at->get<std::string>());
  d.classes = m.classes();
  d.anchors = m.anchors;
  d.prior_size = metadata.value("size", m.size);
  if (m.strides != std::vector<int>(kDetectionStrides.begin(), kDetectionStrides.end()) ||
      m.anchors_per_scale != kAnchorsPerScale)
    throw DataError(file + ": strides / anchors_per_scale are not MYOLOv4's (8, 16 and 3)");
  validate(d);
  return d;
}

StateDict detector_state_dict(const DetectorRun& run) {
  auto dict = detector_export(*run.model.ptr(), run.size, run.category_ids, run.category_names, run.input);
  // How it was trained, where that changes what its weights mean: a frozen probe's trunks are
  // its init's, not finetuned.
  dict.metadata["training"] = {{"freeze", run.config.value("freeze", std::string("none"))}};
  return dict;
}

std::vector<std::string> frozen_children(const std::string& freeze) {
  if (freeze == "none") return {};
  if (freeze == "trunks") return {"rgb", "depth"};
  if (freeze == "encoder") return {"rgb", "depth", "fusion", "rgbd"};
  throw DataError("--freeze '" + freeze + "': expected none, encoder or trunks");
}

namespace {

std::vector<std::string> branch_prefixes(const std::string& branch) {
  if (branch == "rgb") return {"rgb."};
  if (branch == "depth") return {"depth."};
  if (branch == "fusion") return {"fusion.", "rgbd.", "join3.", "join4."};
  throw DataError("unknown branch '" + branch + "' (rgb, depth or fusion)");
}

}  // namespace

LoadReport init_detector_branch(MYoloV4Impl& model, const fs::path& source, const std::string& branch,
                                std::ostream& log) {
  InitSources sources;
  return init_detector_branch(model, sources.tensors(source, log), source.string(), branch, log);
}

LoadReport init_detector_branch(MYoloV4Impl& model, const StateDict& dict, const std::string& name,
                                const std::string& branch, std::ostream& log) {
  return load_branch(model, dict, name, {branch, branch_prefixes(branch)}, log,
                     "another --width, --fuse-at or --depth-encoding?");
}

const StateDict& InitSources::read(const fs::path& source) {
  const std::string key = source.string();
  if (const auto it = read_.find(key); it != read_.end()) return it->second;
  StateDict dict;
  if (fs::is_directory(source)) {
    const auto run = load_detector_run(source);
    dict.tensors = named_state(*run.model);
  } else {
    dict = read_state_dict(source);
  }
  return read_.emplace(key, std::move(dict)).first->second;
}

const StateDict& InitSources::tensors(const fs::path& source, std::ostream& log) {
  const auto& dict = read(source);
  if (noted_.insert(source.string()).second)
    for (const auto& note : dict.notes) log << source.string() << ": " << note << "\n";
  return dict;
}

InitArchitecture InitSources::architecture(const fs::path& source) {
  nlohmann::json recorded;  // config.json of a run, or an export's metadata: the same keys
  if (fs::is_directory(source)) {
    if (!fs::exists(source / "config.json")) return {};
    recorded = read_json(source / "config.json");
  } else {
    recorded = read(source).metadata;
  }
  InitArchitecture out;
  const auto* width = deploy::recorded_setting(recorded, "width");
  const auto* fuse_at = deploy::recorded_setting(recorded, "fuse-at");
  if (width != nullptr && width->is_number()) out.width = width->get<double>();
  if (fuse_at != nullptr && fuse_at->is_string()) out.fuse_at = parse_block(fuse_at->get<std::string>());
  return out;
}

}  // namespace timclr::learn
