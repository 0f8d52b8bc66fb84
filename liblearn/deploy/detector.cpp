#include "liblearn/deploy/detector.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "libdata/augment/letterbox.hpp"
#include "libdata/augment/view_transform.hpp"
#include "libdata/core/error.hpp"
#include "liblearn/deploy/opencv_backend.hpp"

namespace timclr::deploy {

namespace fs = std::filesystem;

namespace {

std::vector<BackendEntry>& table() {
  static std::vector<BackendEntry> entries{opencv_backend_entry()};
  return entries;
}

std::string image_name(std::size_t index, std::size_t count, const char* what) {
  return count > 1 ? std::string(what) + " image " + std::to_string(index) : std::string(what) + " image";
}

// The depth image as CV_16UC1 millimetres (CV_32FC1 metres converted; NaN, negative and
// infinite readings become 0 = no reading; past 65.535 m saturates).
cv::Mat depth_mm(const cv::Mat& depth) {
  if (depth.type() == CV_16UC1) return depth;
  cv::Mat metres = depth.clone();
  metres.forEach<float>([](float& v, const int*) {
    if (!std::isfinite(v) || v < 0) v = 0;
  });
  cv::Mat mm;
  metres.convertTo(mm, CV_16U, 1000.0);
  return mm;
}

}  // namespace

void register_backend(BackendEntry entry) {
  auto& t = table();
  for (auto& e : t)
    if (e.name == entry.name) {
      e = std::move(entry);
      return;
    }
  t.push_back(std::move(entry));
}

const std::vector<BackendEntry>& backends() { return table(); }

Detector Detector::open(const fs::path& path, const DetectorOptions& options) {
  if (!fs::exists(path)) throw DataError(path.string() + ": no such file or directory");
  const BackendEntry* chosen = nullptr;
  std::string names;
  for (const auto& e : backends()) {
    names += (names.empty() ? "" : ", ") + e.name + " (" + e.opens + ")";
    if (options.backend == e.name || (options.backend == "auto" && !chosen && e.accepts(path))) chosen = &e;
  }
  if (!chosen) {
    if (options.backend != "auto")
      throw DataError("--backend " + options.backend + ": not built into this timclr (it has: " + names + ")");
    throw DataError(path.string() + ": no backend of this build opens it (it has: " + names + ")");
  }
  return Detector(chosen->open(path, options), options);
}

Detector::Detector(std::unique_ptr<Backend> backend, const DetectorOptions& options)
    : backend_(std::move(backend)), bgr_(options.bgr) {
  if (options.nms == "detection")
    nms_ = metadata().detection;
  else if (options.nms == "evaluation")
    nms_ = metadata().evaluation;
  else
    throw DataError("nms preset '" + options.nms + "': expected detection or evaluation");
  const auto unit = [](double v, const char* what) {
    if (!(v >= 0 && v <= 1)) throw DataError(std::string(what) + " " + std::to_string(v) + ": must be in [0, 1]");
    return v;
  };
  if (options.score_threshold) nms_.score_threshold = unit(*options.score_threshold, "score threshold");
  if (options.iou_threshold) nms_.iou_threshold = unit(*options.iou_threshold, "IoU threshold");
  if (options.max_detections) {
    if (*options.max_detections < 1) throw DataError("max detections: must be at least 1");
    nms_.max_detections = *options.max_detections;
  }
}

namespace {

// Image `i` of `n`: colour CV_8UC3 (present when the model reads it, or when there is no depth),
// depth CV_16UC1 mm or CV_32FC1 m on the colour image's grid. DataError naming the image.
void check_image(const cv::Mat& rgb, const cv::Mat& d, std::size_t i, std::size_t n, bool uses_rgb) {
  if (!rgb.empty() && rgb.type() != CV_8UC3)
    throw DataError("detect: " + image_name(i, n, "colour") + " must be 8-bit with 3 channels (CV_8UC3), not " +
                    std::to_string(rgb.channels()) + " channels of depth code " + std::to_string(rgb.depth()));
  if (!d.empty() && d.type() != CV_16UC1 && d.type() != CV_32FC1)
    throw DataError("detect: " + image_name(i, n, "depth") +
                    " must be CV_16UC1 millimetres or CV_32FC1 metres, one channel, not " +
                    std::to_string(d.channels()) + " channels of depth code " + std::to_string(d.depth()));
  if (rgb.empty() && (uses_rgb || d.empty()))
    throw DataError("detect: " + image_name(i, n, "colour") + " is empty" +
                    (uses_rgb ? " (the model reads colour)" : ""));
  if (!rgb.empty() && !d.empty() && rgb.size() != d.size())
    throw DataError("detect: " + image_name(i, n, "depth") + " is " + std::to_string(d.cols) + "x" +
                    std::to_string(d.rows) + " but the colour image is " + std::to_string(rgb.cols) + "x" +
                    std::to_string(rgb.rows) + " (register depth to the colour image's grid first)");
}

}  // namespace

std::vector<Detection> Detector::detect(const cv::Mat& rgb, const cv::Mat& depth) {
  return detect_batch({rgb}, depth.empty() ? std::vector<cv::Mat>{} : std::vector<cv::Mat>{depth})[0];
}

std::vector<std::vector<Detection>> Detector::detect_batch(const std::vector<cv::Mat>& rgb,
                                                           const std::vector<cv::Mat>& depth) {
  const auto& m = metadata();
  const std::size_t n = rgb.size();
  if (n == 0) throw DataError("detect: no image");
  if (!depth.empty() && depth.size() != n)
    throw DataError("detect: " + std::to_string(n) + " colour images but " + std::to_string(depth.size()) +
                    " depth images");
  const int side = m.size;
  const std::size_t plane = static_cast<std::size_t>(side) * side;
  // Every image's colour planes and every depth plane with a reading are written whole below;
  // only an image without depth needs its plane zeroed ("no reading"), so the buffers are not
  // cleared per call.
  rgb_blob_.resize(m.uses_rgb() ? n * 3 * plane : 0);
  depth_blob_.resize(m.uses_depth() ? n * plane : 0);
  std::vector<cv::Size> sources(n);
  for (std::size_t i = 0; i < n; ++i) {
    const cv::Mat no_depth;
    const cv::Mat& d = depth.empty() ? no_depth : depth[i];
    check_image(rgb[i], d, i, n, m.uses_rgb());
    sources[i] = rgb[i].empty() ? d.size() : rgb[i].size();
    if (m.uses_rgb()) {
      cv::Mat boxed = augment::letterbox_image(rgb[i], side, cv::INTER_LINEAR, cv::Scalar::all(114));
      if (bgr_) cv::cvtColor(boxed, boxed, cv::COLOR_BGR2RGB);
      augment::normalize_rgb(boxed, rgb_blob_.data() + i * 3 * plane, m.input.rgb_mean.data(), m.input.rgb_std.data());
    }
    if (m.uses_depth() && !d.empty()) {
      const cv::Mat boxed = augment::letterbox_image(depth_mm(d), side, cv::INTER_NEAREST, cv::Scalar(0));
      augment::normalize_depth(boxed, depth_blob_.data() + i * plane, m.input.depth_scale_mm);
    } else if (m.uses_depth()) {
      std::fill_n(depth_blob_.begin() + static_cast<std::ptrdiff_t>(i * plane), plane, 0.0f);
    }
  }
  const auto maps = backend_->forward(m.uses_rgb() ? rgb_blob_.data() : nullptr,
                                      m.uses_depth() ? depth_blob_.data() : nullptr, static_cast<int>(n));
  if (maps.size() != m.strides.size())
    throw DataError("detect: the " + backend_->name() + " backend gave " + std::to_string(maps.size()) +
                    " output maps, the metadata has " + std::to_string(m.strides.size()) + " strides");
  const auto fields = static_cast<std::size_t>(m.anchors_per_scale) * static_cast<std::size_t>(5 + m.classes());
  std::vector<std::vector<Detection>> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<HeadMap> heads;
    for (std::size_t s = 0; s < maps.size(); ++s) {
      const int cells = side / m.strides[s];
      const std::size_t per_image = fields * static_cast<std::size_t>(cells) * cells;
      if (maps[s].size() != per_image * n)
        throw DataError("detect: the " + backend_->name() + " backend's map " + std::to_string(s) + " has " +
                        std::to_string(maps[s].size()) + " values, not " + std::to_string(per_image * n));
      heads.push_back({maps[s].data() + i * per_image, cells, cells, m.strides[s]});
    }
    const auto rows = decode(heads, m.anchors, m.anchors_per_scale, m.classes());
    const auto found =
        select_detections(rows.data(), static_cast<std::int64_t>(rows.size() / (5 + m.classes())), m.classes(), nms_);
    const auto box = augment::letterbox_for(sources[i], side);
    const auto back = [&](float v, double pad, int limit) {
      return static_cast<float>(std::clamp((v - pad) / box.scale, 0.0, static_cast<double>(limit)));
    };
    for (const auto& f : found) {
      Detection d;
      d.x1 = back(f.x1, box.pad_x, sources[i].width);
      d.x2 = back(f.x2, box.pad_x, sources[i].width);
      d.y1 = back(f.y1, box.pad_y, sources[i].height);
      d.y2 = back(f.y2, box.pad_y, sources[i].height);
      if (!(d.x2 > d.x1 && d.y2 > d.y1)) continue;  // wholly in the letterbox padding
      d.score = f.score;
      d.cls = f.cls;
      d.category_id = m.category_id(f.cls);
      out[i].push_back(d);
    }
  }
  return out;
}

}  // namespace timclr::deploy
