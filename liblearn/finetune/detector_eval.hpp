#pragma once
// A trained detector applied to images: detection-shard images (letterboxed, with their
// letterbox recorded) or any RGB-D image pair, mapped back to source pixels, and scored with
// the COCO evaluator (libdata/eval).
#include <filesystem>
#include <functional>
#include <vector>

#include <opencv2/core.hpp>

#include "libdata/eval/coco_evaluator.hpp"
#include "libdata/shards/detection_shard_reader.hpp"
#include "liblearn/detect/nms.hpp"
#include "liblearn/finetune/detector_run.hpp"

namespace timclr::learn {

// Input tensors of letterboxed images, as training made them (finetune_job.hpp's input spec):
// rgb [B,3,S,S] from CV_8UC3 RGB, depth [B,1,S,S] from CV_16UC1 mm (empty Mat = no depth, 0),
// normalised by the run's spec (its mean, std and depth scale).
struct DetectorInput {
  torch::Tensor rgb, depth;
};
DetectorInput make_input(const std::vector<cv::Mat>& rgb, const std::vector<cv::Mat>& depth,
                         const InputSpec& spec = InputSpec());

// Detections of letterboxed images, in letterboxed pixels.
std::vector<std::vector<Detection>> detect_batch(MYoloV4Impl& model, const DetectorInput& input, const NmsConfig& nms);

// Detections mapped to source pixels (shard = source * scale + pad), clipped to the image,
// as COCO results with the dataset's category ids.
std::vector<eval::CocoDetection> to_source(const std::vector<Detection>& dets, const augment::Letterbox& lb,
                                           int source_width, int source_height, int image_id,
                                           const std::vector<int>& category_ids);

// Every image of `source` through the model (batches of `batch`), as COCO results with the
// run's category ids (class index k = run.category_ids[k]).
// `progress(done, total)` is called after each batch when set.
std::vector<eval::CocoDetection> predict_shards(const DetectorRun& run, const shards::DetectionSource& source,
                                                const NmsConfig& nms, int batch = 8,
                                                const std::function<void(std::size_t, std::size_t)>& progress = {});

// The ground truth a detection-shard folder holds, in source pixels, with each box's COCO area
// and crowd flag as the shards record them (pycocotools' rules then ignore crowds):
// what `eval --model` scores against when given shards rather than a dataset.json.
eval::CocoGroundTruthSet shard_ground_truth(const shards::DetectionShardReader& reader);

}  // namespace timclr::learn
