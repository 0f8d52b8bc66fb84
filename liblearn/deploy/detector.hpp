#pragma once
// timclr's person detector inside a program: images in memory in, boxes out. No libtorch in
// this header: the OpenCV DNN backend runs an ONNX export (scripts/export-onnx) without it; the
// libtorch backend (liblearn/finetune/torch_backend.hpp, registered by timclr's tools) runs a
// finetune run directory or a `finetune export` file.
//
//   auto detector = timclr::deploy::Detector::open("detector.onnx");
//   for (const auto& d : detector.detect(bgr, depth_mm)) ...  // boxes in the image's pixels
//
// Every backend gives the network the same input and reads its head maps by one rule: the
// export's metadata (schemas/detector-export.md) fixes the letterbox (bilinear RGB padded with
// 114, nearest-neighbour depth padded with 0, centred), the normalisation, the decode and the
// score / NMS rule (liblearn/deploy/postprocess.hpp); boxes come back in source pixels,
// clipped to the image, a box wholly in the padding dropped.
// A Detector is not thread-safe: give each thread its own (they may share nothing else).
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "liblearn/deploy/export_metadata.hpp"
#include "liblearn/deploy/postprocess.hpp"

namespace timclr::deploy {

struct Detection {
  float x1 = 0, y1 = 0, x2 = 0, y2 = 0;  // source pixels, clipped to the image
  float score = 0;                       // objectness × class probability
  int cls = 0;                           // class index (metadata().category_names[cls])
  int category_id = 0;                   // the dataset's category id
};

struct DetectorOptions {
  std::string backend = "auto";   // auto (by the file: .onnx → opencv, else torch) | opencv | torch
  std::string nms = "detection";  // the export's preset: detection (0.25 / 0.45) | evaluation
  std::optional<double> score_threshold, iou_threshold;  // over the preset's
  std::optional<std::int64_t> max_detections;
  int threads = 0;             // the backend's threads, 0 = one per core
  std::string device = "cpu";  // cpu | cuda (torch: libtorch's CUDA; opencv: OpenCV's CUDA target)
  bool bgr = true;             // colour images in OpenCV's B, G, R order (cv::imread, VideoCapture); false: R, G, B
};

// A runtime that runs the network: inputs letterboxed and normalised, outputs its raw head maps.
class Backend {
 public:
  virtual ~Backend() = default;
  virtual const ExportMetadata& metadata() const = 0;
  virtual std::string name() const = 0;
  // rgb [batch, 3, S, S] and depth [batch, 1, S, S] float32 NCHW (S = metadata().size; a
  // modality's unused input is null) → per output map (stride order) [batch, A (5 + C), H, W].
  virtual std::vector<std::vector<float>> forward(const float* rgb, const float* depth, int batch) = 0;
  virtual int threads() const = 0;
};

// The registry of backends: one table, `opencv` built in; the libtorch backend adds itself
// (register_torch_backend()).
struct BackendEntry {
  std::string name;
  std::string opens;                                          // what it opens, for --help and errors
  std::function<bool(const std::filesystem::path&)> accepts;  // the file kinds `auto` picks it for
  std::function<std::unique_ptr<Backend>(const std::filesystem::path&, const DetectorOptions&)> open;
};
void register_backend(BackendEntry entry);  // replaces an entry of the same name
const std::vector<BackendEntry>& backends();

class Detector {
 public:
  // Opens `path` with the backend the options name (or the first whose `accepts` takes it).
  // DataError naming the path for a file no backend opens, a backend not built in, a file
  // that is not an export, or a bad option (nms preset, thresholds outside [0, 1]).
  static Detector open(const std::filesystem::path& path, const DetectorOptions& options = {});
  // As open, from a backend already made (e.g. a test's).
  Detector(std::unique_ptr<Backend> backend, const DetectorOptions& options);

  // One image: `rgb` CV_8UC3 (order as options.bgr says), `depth` CV_16UC1 millimetres or
  // CV_32FC1 metres (ROS's two depth encodings; NaN and 0 = no reading) of the same size, or
  // empty (a depth model then sees no reading anywhere; needs_depth() says whether it wants one).
  // A depth-only model takes an empty `rgb` (its size is then depth's). DataError naming the
  // image (and its index in a batch) for an empty image, a wrong type or channel count, or
  // sizes that differ.
  std::vector<Detection> detect(const cv::Mat& rgb, const cv::Mat& depth = cv::Mat());
  // A batch: one forward pass where the backend takes the batch (an ONNX graph of a fixed batch
  // runs image by image). `depth` may be empty (no depth for any) or as long as `rgb`.
  std::vector<std::vector<Detection>> detect_batch(const std::vector<cv::Mat>& rgb, const std::vector<cv::Mat>& depth);

  const ExportMetadata& metadata() const { return backend_->metadata(); }
  std::string backend() const { return backend_->name(); }
  int threads() const { return backend_->threads(); }
  const NmsConfig& nms() const { return nms_; }
  bool needs_depth() const { return metadata().uses_depth(); }

 private:
  std::shared_ptr<Backend> backend_;
  NmsConfig nms_;
  bool bgr_ = true;
  std::vector<float> rgb_blob_, depth_blob_;  // reused across calls
};

}  // namespace timclr::deploy
