#pragma once
// What a detector export says about itself (schemas/detector-export.md, format_version 3): the
// metadata of `finetune export`'s detector.pt, which scripts/export-onnx copies into the ONNX
// graph (metadata_props "timclr", with an "onnx" entry). Everything a runtime needs to turn an
// image into the network's input and its outputs into boxes. No libtorch here.
#include <array>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "libdata/augment/view_transform.hpp"
#include "liblearn/deploy/postprocess.hpp"

namespace timclr::deploy {

// The detector metadata this version writes (3: the settings under their flags' names, as in a
// run's config.json) and the oldest it reads (2: the same with "fuse_at", "depth_encoding").
inline constexpr int kDetectorFormatVersion = 3;

// A setting an export's metadata records ("fuse-at", "depth-encoding", "unimodal-at"): under its
// flag's name, the one spelling config.json uses too (detector format_version 3, encoder 2), or
// under the snake_case key of older exports ("fuse_at"); nullptr when neither is there.
const nlohmann::json* recorded_setting(const nlohmann::json& metadata, const std::string& flag);

// How an image becomes the network's input: a run's config.json and an export's "input" entry.
struct InputSpec {
  std::array<float, 3> rgb_mean{augment::kImagenetMean[0], augment::kImagenetMean[1], augment::kImagenetMean[2]};
  std::array<float, 3> rgb_std{augment::kImagenetStd[0], augment::kImagenetStd[1], augment::kImagenetStd[2]};
  float depth_scale_mm = augment::kDepthScaleMm;  // depth input = min(mm / depth_scale_mm, 1)
  // Every rule a second runtime needs (schemas/detector-export.md: letterbox, interpolation and
  // padding per modality, normalisation), with the numbers above.
  nlohmann::json to_json() const;
  // From a run's "input" (only the numbers are read; a run without one has the defaults).
  // DataError naming the key on a wrong shape, a non-finite value or a non-positive std or scale.
  static InputSpec from_json(const nlohmann::json& input);
};

struct ExportMetadata {
  std::string modality;        // rgbd | rgb | depth
  std::string depth_encoding;  // raw | colorjet
  int size = 0;                // the side the network runs at (an exported graph's, else the training side)
  int batch = 0;               // an exported graph's fixed batch (0: any, "dynamic")
  std::vector<std::array<float, 2>> anchors;
  int anchors_per_scale = 3;
  std::vector<int> strides;  // one per output map, in output order
  std::vector<int> category_ids;
  std::vector<std::string> category_names;  // class-index order
  InputSpec input;
  NmsConfig evaluation = NmsConfig::evaluation(), detection = NmsConfig::detection();
  // An exported graph's own entry: "onnx" or "torchscript" (empty for a .pt or a run), its
  // input names (rgb, depth) and output names, in the graph's order.
  std::string graph;
  std::vector<std::string> graph_inputs, graph_outputs;
  nlohmann::json json;  // the whole metadata as read

  bool uses_rgb() const { return modality != "depth"; }
  bool uses_depth() const { return modality != "rgb"; }
  std::int64_t classes() const { return static_cast<std::int64_t>(category_ids.size()); }
  // The category id / name of class index `cls`.
  int category_id(int cls) const { return category_ids.at(static_cast<std::size_t>(cls)); }

  // From an export's metadata; `file` names it in errors. DataError naming the file and the key
  // for another format, format_version 1 (re-export it with `timclr finetune export`), or a
  // missing, mistyped or inconsistent field (anchors ≠ strides × anchors_per_scale, categories
  // of two lengths, a side that is not a positive multiple of every stride).
  static ExportMetadata from_json(const nlohmann::json& metadata, const std::string& file);
};

// One input of an exported graph for one chunk of a call: its name, its channels and its first
// image's data (NCHW float32, S x S).
struct GraphInput {
  std::string name;
  int channels = 0;
  const float* data = nullptr;
};

// A backend's call of `batch` images as the graph takes them: `metadata.batch` at a time when
// the graph's batch is fixed, all at once when it is free (0). `run(images, inputs)` gets each
// chunk's image count and its inputs in `names`' order (rgb [images, 3, S, S], depth
// [images, 1, S, S]), chunks in order. DataError naming `graph` when `batch` is not a multiple
// of the fixed batch, or when the graph has an input the metadata's modality lacks (null buffer).
void for_each_graph_chunk(const ExportMetadata& metadata, const std::vector<std::string>& names, const float* rgb,
                          const float* depth, int batch, const std::string& graph,
                          const std::function<void(int images, const std::vector<GraphInput>& inputs)>& run);

}  // namespace timclr::deploy
