#include "liblearn/deploy/export_metadata.hpp"

#include <cmath>
#include <limits>

#include "libdata/core/error.hpp"
#include "libdata/core/json_fields.hpp"

namespace timclr::deploy {

nlohmann::json InputSpec::to_json() const {
  return {{"rgb",
           {{"channels", "R, G, B"},
            {"value", "(v / 255 - mean) / std per channel, v the 8-bit value"},
            {"mean", rgb_mean},
            {"std", rgb_std},
            {"interpolation", "bilinear (cv::INTER_LINEAR)"},
            {"pad", 114}}},
          {"depth",
           {{"value", "min(millimetres / depth_scale_mm, 1); 0 = no reading"},
            {"depth_scale_mm", depth_scale_mm},
            {"interpolation", "nearest (cv::INTER_NEAREST)"},
            {"pad", 0}}},
          {"letterbox",
           {{"scale", "min(size / width, size / height)"},
            {"resized", "round(width * scale) x round(height * scale)"},
            {"pad", "pad_x = floor((size - resized width) / 2), pad_y likewise; the image at (pad_x, pad_y)"},
            {"to_source", "x_source = (x - pad_x) / scale, y likewise, clipped to the image"}}},
          {"layout", "NCHW float32: rgb [B, 3, size, size], depth [B, 1, size, size]"},
          // format_version 1's keys, still read by older readers.
          {"rgb_mean", rgb_mean},
          {"rgb_std", rgb_std},
          {"depth_scale_mm", depth_scale_mm}};
}

InputSpec InputSpec::from_json(const nlohmann::json& input) {
  InputSpec spec;
  if (!input.is_object()) return spec;
  const auto triple = [&](const char* key, std::array<float, 3>& out, bool positive) {
    if (!input.contains(key)) return;
    const auto& v = input.at(key);
    if (!v.is_array() || v.size() != 3) throw DataError(std::string("input.") + key + ": expected 3 numbers");
    for (std::size_t i = 0; i < 3; ++i) {
      if (!v[i].is_number()) throw DataError(std::string("input.") + key + ": expected 3 numbers");
      const double x = v[i].get<double>();
      if (!std::isfinite(x) || (positive && !(x > 0)))
        throw DataError(std::string("input.") + key + ": " + v.dump() + (positive ? " must be positive" : ""));
      out[i] = static_cast<float>(x);
    }
  };
  triple("rgb_mean", spec.rgb_mean, false);
  triple("rgb_std", spec.rgb_std, true);
  if (input.contains("depth_scale_mm")) {
    const auto& v = input.at("depth_scale_mm");
    if (!v.is_number() || !(v.get<double>() > 0) || !std::isfinite(v.get<double>()))
      throw DataError("input.depth_scale_mm: " + v.dump() + " must be a positive number");
    spec.depth_scale_mm = v.get<float>();
  }
  return spec;
}

namespace {

[[noreturn]] void bad(const std::string& file, const std::string& key, const std::string& what) {
  throw DataError(file + ": metadata " + key + ": " + what);
}

long integer_value(const nlohmann::json& v, const std::string& key, const std::string& file, long lo, long hi) {
  const auto n = integer_in(v, lo, hi);
  if (!n)
    bad(file, key, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + v.dump());
  return static_cast<long>(*n);
}

long integer(const nlohmann::json& j, const std::string& key, const std::string& file, long lo, long hi) {
  if (!j.contains(key)) bad(file, key, "missing");
  return integer_value(j.at(key), key, file, lo, hi);
}

std::string text(const nlohmann::json& j, const std::string& key, const std::string& file,
                 const std::vector<std::string>& choices) {
  if (!j.contains(key) || !j.at(key).is_string()) bad(file, key, "missing or not a string");
  const auto v = j.at(key).get<std::string>();
  for (const auto& c : choices)
    if (v == c) return v;
  bad(file, key, "'" + v + "' is not one of the values this version reads");
}

NmsConfig preset(const nlohmann::json& j, const std::string& key, const std::string& file, NmsConfig fallback) {
  if (!j.contains("nms") || !j["nms"].is_object() || !j["nms"].contains(key)) return fallback;
  const auto& p = j["nms"][key];
  const auto number = [&](const char* field, double lo, double hi) {
    if (!p.is_object() || !p.contains(field) || !p[field].is_number() || !(p[field].get<double>() >= lo) ||
        !(p[field].get<double>() <= hi))
      bad(file, "nms." + key + "." + field,
          "expected a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return p[field].get<double>();
  };
  NmsConfig c;
  c.score_threshold = number("score_threshold", 0, 1);
  c.iou_threshold = number("iou_threshold", 0, 1);
  c.max_detections = static_cast<std::int64_t>(integer(p, "max_detections", file, 1, 1 << 20));
  c.pre_nms = static_cast<std::int64_t>(integer(p, "pre_nms", file, 1, 1 << 24));
  return c;
}

}  // namespace

const nlohmann::json* recorded_setting(const nlohmann::json& metadata, const std::string& flag) {
  if (!metadata.is_object()) return nullptr;
  std::string legacy = flag;
  for (auto& c : legacy)
    if (c == '-') c = '_';
  for (const auto& key : {flag, legacy}) {
    const auto it = metadata.find(key);
    if (it != metadata.end()) return &*it;
  }
  return nullptr;
}

ExportMetadata ExportMetadata::from_json(const nlohmann::json& j, const std::string& file) {
  if (!j.is_object() || !j.contains("format") || j["format"] != "timclr-detector")
    throw DataError(file +
                    ": not a timclr detector export (no metadata \"format\": \"timclr-detector\"; "
                    "`timclr finetune export RUN --out detector.pt` writes one)");
  const auto version = integer(j, "format_version", file, 1, 1 << 20);
  if (version == 1)
    throw DataError(file +
                    ": a format_version 1 export (anchors as text); re-export it with `timclr finetune "
                    "export RUN --out detector.pt` (the run directory itself opens too)");
  if (version > kDetectorFormatVersion)
    bad(file, "format_version",
        std::to_string(version) + " is newer than this version reads (" + std::to_string(kDetectorFormatVersion) + ")");
  ExportMetadata m;
  m.json = j;
  m.modality = text(j, "modality", file, {"rgbd", "rgb", "depth"});
  const auto* encoding = recorded_setting(j, "depth-encoding");
  if (encoding != nullptr && (!encoding->is_string() || (*encoding != "raw" && *encoding != "colorjet")))
    bad(file, "depth-encoding", "expected one of raw, colorjet");
  m.depth_encoding = encoding != nullptr ? encoding->get<std::string>() : "raw";
  m.anchors_per_scale = static_cast<int>(integer(j, "anchors_per_scale", file, 1, 64));
  if (!j.contains("strides") || !j["strides"].is_array() || j["strides"].empty())
    bad(file, "strides", "expected a list of positive integers");
  for (std::size_t s = 0; s < j["strides"].size(); ++s)
    m.strides.push_back(static_cast<int>(integer_value(j["strides"][s], "strides", file, 1, 1 << 12)));
  // An exported graph's entry ("onnx" from scripts/export-onnx, "torchscript" from
  // scripts/export-torchscript) fixes the side and batch and names the inputs and outputs.
  const char* graph = nullptr;
  for (const char* key : {"onnx", "torchscript"})
    if (!graph && j.contains(key) && j[key].is_object()) graph = key;
  m.graph = graph ? graph : "";
  m.size = static_cast<int>(integer(graph ? j[graph] : j, "size", file, 1, 1 << 16));
  if (graph) {
    const std::string where = std::string(graph) + ".";
    for (const char* key : {"inputs", "outputs"}) {
      const auto& names = j[graph].value(key, nlohmann::json());
      if (!names.is_array() || names.empty()) bad(file, where + key, "expected the graph's names");
      for (const auto& name : names) {
        if (!name.is_string()) bad(file, where + key, "expected strings");
        (std::string(key) == "inputs" ? m.graph_inputs : m.graph_outputs).push_back(name.get<std::string>());
      }
    }
    for (const auto& name : m.graph_inputs)
      if (name != "rgb" && name != "depth") bad(file, where + "inputs", "'" + name + "' is neither rgb nor depth");
    if (j[graph].contains("batch") && j[graph]["batch"] != "dynamic")
      m.batch = static_cast<int>(integer(j[graph], "batch", file, 1, 1 << 16));
  }
  for (const int s : m.strides)
    if (m.size % s != 0)
      bad(file, "size", std::to_string(m.size) + " is not a multiple of stride " + std::to_string(s));
  if (!j.contains("anchors") || !j["anchors"].is_array() ||
      j["anchors"].size() != m.strides.size() * static_cast<std::size_t>(m.anchors_per_scale))
    bad(file, "anchors", "expected " + std::to_string(m.strides.size() * m.anchors_per_scale) + " [w, h] pairs");
  for (const auto& a : j["anchors"]) {
    if (!a.is_array() || a.size() != 2 || !a[0].is_number() || !a[1].is_number() || !(a[0].get<double>() > 0) ||
        !(a[1].get<double>() > 0) || !std::isfinite(a[0].get<double>()) || !std::isfinite(a[1].get<double>()))
      bad(file, "anchors", a.dump() + " is not a pair of positive numbers");
    m.anchors.push_back({a[0].get<float>(), a[1].get<float>()});
  }
  const auto& cats = j.value("categories", nlohmann::json());
  if (!cats.is_object() || !cats.contains("ids") || !cats.contains("names") || !cats["ids"].is_array() ||
      !cats["names"].is_array() || cats["ids"].size() != cats["names"].size() || cats["ids"].empty())
    bad(file, "categories", "expected \"ids\" and \"names\", two lists of one length");
  for (std::size_t k = 0; k < cats["ids"].size(); ++k) {
    m.category_ids.push_back(
        static_cast<int>(integer_value(cats["ids"][k], "categories.ids", file, 0, std::numeric_limits<int>::max())));
    if (!cats["names"][k].is_string()) bad(file, "categories.names", "expected strings");
    m.category_names.push_back(cats["names"][k].get<std::string>());
  }
  try {
    m.input = InputSpec::from_json(j.value("input", nlohmann::json()));
  } catch (const DataError& e) {
    throw DataError(file + ": metadata " + e.what());
  }
  m.evaluation = preset(j, "evaluation", file, NmsConfig::evaluation());
  m.detection = preset(j, "detection", file, NmsConfig::detection());
  return m;
}

void for_each_graph_chunk(const ExportMetadata& metadata, const std::vector<std::string>& names, const float* rgb,
                          const float* depth, int batch, const std::string& graph,
                          const std::function<void(int images, const std::vector<GraphInput>& inputs)>& run) {
  if (batch <= 0) return;  // no image, no chunk
  const int step = metadata.batch > 0 ? metadata.batch : batch;
  if (batch % step != 0)
    throw DataError("detect: the " + graph + " takes batches of " + std::to_string(step) + ", not " +
                    std::to_string(batch) + " images (export it with --batch 1 or 0)");
  const std::size_t plane = static_cast<std::size_t>(metadata.size) * static_cast<std::size_t>(metadata.size);
  std::vector<GraphInput> inputs(names.size());
  for (int first = 0; first < batch; first += step) {
    for (std::size_t k = 0; k < names.size(); ++k) {
      const bool is_rgb = names[k] == "rgb";
      const float* data = is_rgb ? rgb : depth;
      if (data == nullptr)
        throw DataError("detect: the " + graph + " has an input '" + names[k] + "' the metadata's modality lacks");
      const int channels = is_rgb ? 3 : 1;
      inputs[k] = {names[k], channels, data + static_cast<std::size_t>(first) * channels * plane};
    }
    run(step, inputs);
  }
}

}  // namespace timclr::deploy
