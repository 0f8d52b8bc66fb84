#pragma once
// A label-free check of a pretrained encoder: pair retrieval. For N pairs of videos the encoder
// never trained on, embed view 1 (frame t1) and view 2 (frame t2), both the un-augmented centre
// square at the training size; for each i, rank the N view-2 embeddings by their similarity to
// view 1 of pair i. top-k = the fraction of pairs whose own view 2 is among the k nearest (its
// rank counts the candidates above it and half of those tied with it).
// Chance is k / N. Measured per representation (fused, RGB, depth), encoder in eval mode.
// video_top1 = the fraction whose nearest view 2 comes from the same video (sample) as view 1,
// whichever pair it is: the invariance that frame pairs of one video teach. Several pairs of
// one video lie close in time, so pair top-1 is ambiguous between them and video top-1 is not;
// its chance is Σ_v (pairs of v / N)² (video_chance).
//
// Chance alone is no scale for these numbers: two frames of one video share their room, light
// and performer, so matchers that learned nothing retrieve many pairs. Two such matchers score
// the same views beside every encoder:
//   thumbnail  each view area-averaged to 8x8 (RGB in its ImageNet-normalised values, depth in
//              [0, 1]; rgbd = both, each centred and scaled to unit length, concatenated),
//              nearest by squared L2 distance;
//   histogram  a joint 8x8x8 RGB colour histogram (of the un-normalised colours in [0, 1]) and a
//              64-bin depth histogram over [0, 1] (0 = no reading in bin 0), each summing to 1
//              (rgbd = both concatenated), nearest by histogram intersection.
#include <array>
#include <functional>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "libdata/shards/pair_record.hpp"
#include "liblearn/backbones/rgbd_encoder.hpp"

namespace timclr::learn {

struct RetrievalScore {
  std::string representation;  // rgbd | rgb | depth
  double top1 = 0, top5 = 0;
  double video_top1 = 0, video_chance = 0;
  std::size_t candidates = 0;
};

// What pair retrieval compares: features per representation (rgbd, rgb, depth) of a batch of
// views (rgb [B,3,S,S] ImageNet-normalised, depth [B,1,S,S] in [0, 1], on the CPU), and a
// similarity of two feature matrices ([N,K] x [M,K] -> [N,M], larger = nearer).
struct Matcher {
  std::string name;
  std::function<std::array<torch::Tensor, 3>(const torch::Tensor& rgb, const torch::Tensor& depth)> features;
  std::function<torch::Tensor(const torch::Tensor& a, const torch::Tensor& b)> similarity;
};

// The encoder's representations, compared by cosine similarity (run on `device`).
Matcher encoder_matcher(RgbdEncoder encoder, torch::Device device);
// The two baselines above.
Matcher thumbnail_matcher();
Matcher histogram_matcher();

// Scores of every matcher on the same views, one pass over `pairs`: out[m][r], r in the order
// rgbd, rgb, depth. DataError with fewer than 2 pairs.
std::vector<std::vector<RetrievalScore>> pair_retrieval(const std::vector<Matcher>& matchers,
                                                        const shards::PairSource& pairs, int size,
                                                        std::size_t batch = 64);

// One encoder alone.
std::vector<RetrievalScore> pair_retrieval(RgbdEncoder encoder, const shards::PairSource& pairs, int size,
                                           torch::Device device, std::size_t batch = 64);

}  // namespace timclr::learn
