#include "liblearn/finetune/detector_eval.hpp"

#include <algorithm>

#include "libdata/augment/view_transform.hpp"
#include "libdata/core/error.hpp"
#include "liblearn/detect/yolo_loss.hpp"

namespace timclr::learn {

DetectorInput make_input(const std::vector<cv::Mat>& rgb, const std::vector<cv::Mat>& depth, const InputSpec& spec) {
  if (rgb.empty()) throw DataError("make_input: no image");
  const auto b = static_cast<std::int64_t>(rgb.size());
  const auto h = rgb[0].rows, w = rgb[0].cols;
  DetectorInput in;
  in.rgb = torch::empty({b, 3, h, w});
  in.depth = torch::zeros({b, 1, h, w});
  for (std::int64_t i = 0; i < b; ++i) {
    if (rgb[i].rows != h || rgb[i].cols != w || rgb[i].type() != CV_8UC3)
      throw DataError("make_input: images of a batch must all be " + std::to_string(w) + "x" + std::to_string(h) +
                      " 8-bit RGB");
    augment::normalize_rgb(rgb[i], in.rgb[i].data_ptr<float>(), spec.rgb_mean.data(), spec.rgb_std.data());
    if (i < static_cast<std::int64_t>(depth.size()) && !depth[i].empty()) {
      if (depth[i].rows != h || depth[i].cols != w || depth[i].type() != CV_16UC1)
        throw DataError("make_input: depth must be 16-bit, " + std::to_string(w) + "x" + std::to_string(h));
      augment::normalize_depth(depth[i], in.depth[i].data_ptr<float>(), spec.depth_scale_mm);
    }
  }
  return in;
}

std::vector<std::vector<Detection>> detect_batch(MYoloV4Impl& model, const DetectorInput& input, const NmsConfig& nms) {
  torch::NoGradGuard no_grad;
  const auto device = model.parameters().front().device();
  const auto out = model.forward(input.rgb.to(device), input.depth.to(device));
  const auto rows = decode(out, model.config().anchors).to(torch::kCPU);
  std::vector<std::vector<Detection>> result;
  for (std::int64_t i = 0; i < rows.size(0); ++i) result.push_back(select_detections(rows[i], nms));
  return result;
}

std::vector<eval::CocoDetection> to_source(const std::vector<Detection>& dets, const augment::Letterbox& lb,
                                           int source_width, int source_height, int image_id,
                                           const std::vector<int>& category_ids) {
  std::vector<eval::CocoDetection> out;
  const auto back = [&](double v, double pad, double limit) { return std::clamp((v - pad) / lb.scale, 0.0, limit); };
  for (const auto& d : dets) {
    const double x1 = back(d.x1, lb.pad_x, source_width), x2 = back(d.x2, lb.pad_x, source_width);
    const double y1 = back(d.y1, lb.pad_y, source_height), y2 = back(d.y2, lb.pad_y, source_height);
    if (!(x2 > x1 && y2 > y1)) continue;  // wholly in the letterbox padding
    eval::CocoDetection c;
    c.image_id = image_id;
    c.category_id = category_ids.at(static_cast<std::size_t>(d.cls));
    c.box = {x1, y1, x2 - x1, y2 - y1};
    c.score = d.score;
    out.push_back(c);
  }
  return out;
}

std::vector<eval::CocoDetection> predict_shards(const DetectorRun& run, const shards::DetectionSource& source,
                                                const NmsConfig& nms, int batch,
                                                const std::function<void(std::size_t, std::size_t)>& progress) {
  if (source.image_size() % 16 != 0)
    throw DataError("the shards' side " + std::to_string(source.image_size()) +
                    " is not a multiple of 16 (rebuild them with timclr labels shards --size)");
  std::vector<eval::CocoDetection> all;
  for (std::size_t first = 0; first < source.size(); first += static_cast<std::size_t>(batch)) {
    const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(batch), source.size() - first);
    std::vector<shards::DetectionRecord> records;
    std::vector<cv::Mat> rgb, depth;
    for (std::size_t i = 0; i < n; ++i) {
      records.push_back(source.read(first + i));
      rgb.push_back(records.back().rgb);
      depth.push_back(records.back().depth);
    }
    const auto dets = detect_batch(*run.model.ptr(), make_input(rgb, depth, run.input), nms);
    for (std::size_t i = 0; i < n; ++i) {
      const auto& r = records[i];
      auto c = to_source(dets[i], r.letterbox, r.source_width, r.source_height, r.image_id, run.category_ids);
      all.insert(all.end(), c.begin(), c.end());
    }
    if (progress) progress(first + n, source.size());
  }
  return all;
}

eval::CocoGroundTruthSet shard_ground_truth(const shards::DetectionShardReader& reader) {
  eval::CocoGroundTruthSet gt;
  for (std::size_t k = 0; k < reader.category_ids().size(); ++k)
    gt.categories.push_back({reader.category_ids()[k], reader.category_names()[k]});
  std::int64_t id = 1;
  for (std::size_t i = 0; i < reader.size(); ++i) {
    const auto r = reader.read_labels(i);
    gt.image_ids.push_back(r.image_id);
    for (std::size_t b = 0; b < r.boxes.size(); ++b) {
      const auto& box = r.boxes[b];
      eval::CocoGroundTruth g;
      g.id = id++;
      g.image_id = r.image_id;
      g.category_id = r.categories[b];
      g.box = {(box[0] - r.letterbox.pad_x) / r.letterbox.scale, (box[1] - r.letterbox.pad_y) / r.letterbox.scale,
               box[2] / r.letterbox.scale, box[3] / r.letterbox.scale};
      g.area = r.area[b];  // COCO's area field, as recorded (w * h when the source had none)
      g.crowd = r.crowd[b] != 0;
      gt.annotations.push_back(g);
    }
  }
  return gt;
}

}  // namespace timclr::learn
