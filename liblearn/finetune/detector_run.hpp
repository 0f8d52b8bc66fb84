#pragma once
// A MYOLOv4 run directory, as `timclr finetune` writes it and `eval --model`, `detect` and
// `finetune export` read it:
//   RUN_DIR/config.json     every setting (finetune_options), "learner": "myolov4", the resolved
//                           anchors, the categories in class-index order, the input spec and the
//                           training shards' manifest digest; `--config` reruns the job
//   RUN_DIR/checkpoint.pt   "model/model.*" (trained weights), "model/ema.*" (their EMA, used for
//                           evaluation, detection and export), optimiser state, position
//   RUN_DIR/metrics.jsonl, RUN_DIR/loss.png, RUN_DIR/val-metrics.json (with --val)
#include <array>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "libdata/core/options.hpp"
#include "liblearn/deploy/export_metadata.hpp"
#include "liblearn/detect/myolov4.hpp"
#include "liblearn/io/state_dict.hpp"

namespace timclr::shards {
class DetectionShardReader;
}  // namespace timclr::shards

namespace timclr::learn {

// The settings of `timclr finetune`, with their defaults (the paper's schedule: SGD, lr 0.01,
// 26 epochs, nominal batch 64).
const std::vector<OptionDecl>& finetune_options();
// Settings that may differ on --resume (they do not change the numbers, or only as threads do).
const std::set<std::string>& finetune_resume_free();

// "w,h,w,h,..." (12 numbers) -> 6 anchors; DataError naming the text otherwise.
std::vector<std::array<float, 2>> parse_anchors(const std::string& text);
std::string format_anchors(const std::vector<std::array<float, 2>>& anchors);
// What the k-means anchors fit: every training box's (w, h), scaled from the shards' side to
// `size`; crowd regions (never targets) and empty boxes left out.
std::vector<std::array<float, 2>> anchor_box_sizes(const shards::DetectionShardReader& reader, int size);

// The model a resolved config describes.
DetectorConfig detector_config(const nlohmann::json& config);

// The training state a run checkpoints: the model and the EMA of its weights (no gradient).
class DetectorStateImpl : public torch::nn::Module {
 public:
  explicit DetectorStateImpl(const DetectorConfig& config);
  // ema ← d ema + (1 − d) model over floating parameters and buffers (integer buffers copied),
  // d = decay (1 − exp(−count / tau)) (YOLOv5's ramp: early steps follow the model closely);
  // `count` is this update's number (1 for the first), which ema_updates then holds.
  void update_ema(double decay, double tau, std::int64_t count);
  // ema ← model exactly (after the initial weights are loaded).
  void reset_ema();
  MYoloV4 model{nullptr}, ema{nullptr};
  torch::Tensor updates;  // int64 scalar buffer
};
TORCH_MODULE(DetectorState);

// How an image becomes the network's input: the deploy library's (liblearn/deploy/export_metadata.hpp).
using InputSpec = deploy::InputSpec;

struct DetectorRun {
  nlohmann::json config;
  InputSpec input;
  MYoloV4 model{nullptr};  // the EMA weights, in eval mode
  std::vector<int> category_ids;
  std::vector<std::string> category_names;
  int size = 0;  // training side
};

// Loads a finetune run onto `device`. DataError naming the directory when it is not a run (no
// config.json), was made by another learner (e.g. a pretraining run), or has no checkpoint. With
// `fold_bn` the model is made for inference: its BatchNorms folded into their convs on the device
// (fold_batch_norms; the model must then stay on that device) and, on CPU, channels-last weights
// where they pay at batch 1 and the run's side (MYoloV4Impl::channels_last_pays: 416 px yes,
// 128 px at width 1 no); the same maps to float rounding. Eval, detect and --val load
// it so; export and --init do not.
DetectorRun load_detector_run(const std::filesystem::path& run_dir, bool fold_bn = false,
                              torch::Device device = torch::kCPU);

// The detector's weights as a plain state dict with metadata (schemas/detector-export.md, format
// version 2: numeric anchors and strides, the NMS presets and score rule, the input spec).
// Its metadata also says how the run trained where that changes what the weights mean:
// "training": {"freeze": none | encoder | trunks}.
StateDict detector_state_dict(const DetectorRun& run);

// The detector's children that --freeze keeps fixed (names of MYoloV4Impl's modules): none ->
// {}, trunks -> rgb, depth; encoder -> rgb, depth, fusion, rgbd (what a pretraining export
// initialises; the joins of fuse-at c4 / c5 start new and are trained). DataError otherwise.
std::vector<std::string> frozen_children(const std::string& freeze);
// The export's metadata alone (detector_export's), for a model of `config`.
nlohmann::json detector_metadata(const DetectorConfig& config, int size, const std::vector<int>& category_ids,
                                 const std::vector<std::string>& category_names, const InputSpec& input);
// The model an export's metadata describes (its width, fusion point, modality, encoding,
// classes and anchors). DataError naming `file` when the metadata does not parse
// (deploy::ExportMetadata::from_json) or describes another network.
DetectorConfig detector_config_of_export(const nlohmann::json& metadata, const std::string& file);
// The same for any model (e.g. bench detector's random one): `size` the side it was trained at,
// categories in class-index order.
StateDict detector_export(MYoloV4Impl& model, int size, const std::vector<int>& category_ids,
                          const std::vector<std::string>& category_names, const InputSpec& input);

// Initialises a branch of `model` ("rgb", "depth" or "fusion" = fusion / rgbd / join tensors)
// from `source`: a `timclr pretrain export` file, a torchvision ResNet-18 state dict (rgb and
// depth only; depth averages conv1 over its input channels), or a finetune RUN_DIR (its EMA
// weights). Prints the report to `log`; DataError on a shape mismatch (naming every tensor) or
// when nothing of the branch was found in the source.
LoadReport init_detector_branch(MYoloV4Impl& model, const std::filesystem::path& source, const std::string& branch,
                                std::ostream& log);

// What an --init source says of the network it came from (each absent when it does not say).
struct InitArchitecture {
  std::optional<double> width;
  std::optional<Block> fuse_at;
};

// The --init sources of one finetune job, each read at most once however many branches and
// checks use it: a file's state dict (tensors, reader notes, metadata), or a finetune RUN_DIR's
// EMA tensors and config.json.
class InitSources {
 public:
  // The tensors `source` holds; its reader's notes go to `log` the first time they are asked for.
  const StateDict& tensors(const std::filesystem::path& source, std::ostream& log);
  // The width and fusion point `source` records: an export's metadata or a run's config.json
  // (deploy::recorded_setting); empty for a file without them (a torchvision state dict).
  InitArchitecture architecture(const std::filesystem::path& source);

 private:
  const StateDict& read(const std::filesystem::path& source);
  std::map<std::string, StateDict> read_;
  std::set<std::string> noted_;
};

// init_detector_branch from a source already read (`name` names it in the report and errors).
LoadReport init_detector_branch(MYoloV4Impl& model, const StateDict& dict, const std::string& name,
                                const std::string& branch, std::ostream& log);

}  // namespace timclr::learn
