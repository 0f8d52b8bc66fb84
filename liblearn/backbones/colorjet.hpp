#pragma once
// ColorJet: depth as a 3-channel image, the input of CJ-MYOLOv4 (the paper's baseline that feeds
// colour-mapped depth to an RGB network) and of an encoder pretrained on it (--depth-encoding
// colorjet). The classic jet colour map of depth in [0, 1] (the shape of OpenCV's COLORMAP_JET:
// blue near, red far), 0 (no reading) black: [B,1,S,S] -> [B,3,S,S] in [0, 1].
#include <string>
#include <vector>

#include <torch/torch.h>

namespace timclr::learn {

torch::Tensor colorjet(const torch::Tensor& depth);

// The depth encodings a network may take: raw (1 channel) | colorjet (3 channels).
const std::vector<std::string>& depth_encodings();
// Input channels of the depth trunk for an encoding (DataError naming the flag for another).
std::int64_t depth_channels(const std::string& encoding);
// `depth` as the trunk takes it: itself (raw) or colorjet(depth).
torch::Tensor encode_depth(const torch::Tensor& depth, const std::string& encoding);

}  // namespace timclr::learn
