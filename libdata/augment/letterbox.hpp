#pragma once
// Letterboxing: an image of any size fitted, aspect kept and centred, into a square of side S,
// the rest filled (114 grey for RGB, 0 = no reading for depth). Detection shards store images
// this way (schemas/detection-shards.md), and `timclr detect` letterboxes a user's image the
// same way before the model sees it; a box maps back by source = (shard - pad) / scale.
#include <opencv2/core.hpp>

namespace timclr::augment {

struct Letterbox {
  double scale = 1;
  double pad_x = 0, pad_y = 0;  // shard = source * scale + pad
};

// The transform that fits `source` into a `size` x `size` square, centred, aspect kept.
Letterbox letterbox_for(cv::Size source, int size);
// Applies it (interpolation: cv::INTER_LINEAR for RGB, cv::INTER_NEAREST for depth).
cv::Mat letterbox_image(const cv::Mat& source, int size, int interpolation, const cv::Scalar& fill);

}  // namespace timclr::augment
