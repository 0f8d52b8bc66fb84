#include "liblearn/detect/nms.hpp"

namespace timclr::learn {

torch::Tensor nms(const torch::Tensor& boxes_in, const torch::Tensor& scores_in, double iou_threshold,
                  const torch::Tensor& classes_in) {
  const auto boxes = boxes_in.to(torch::kCPU, torch::kFloat).contiguous();
  const auto scores = scores_in.to(torch::kCPU, torch::kFloat).contiguous();
  const auto classes = classes_in.defined() ? classes_in.to(torch::kCPU, torch::kLong).contiguous() : torch::Tensor();
  const auto keep =
      deploy::nms(boxes.data_ptr<float>(), scores.data_ptr<float>(),
                  classes.defined() ? classes.data_ptr<std::int64_t>() : nullptr, boxes.size(0), iou_threshold);
  return torch::tensor(keep, torch::kLong).view({static_cast<std::int64_t>(keep.size())});
}

std::vector<Detection> select_detections(const torch::Tensor& rows_in, const NmsConfig& config) {
  const auto rows = rows_in.to(torch::kCPU, torch::kFloat).contiguous();
  return deploy::select_detections(rows.data_ptr<float>(), rows.size(0), rows.size(1) - 5, config);
}

}  // namespace timclr::learn
