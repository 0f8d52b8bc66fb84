#pragma once
// A label-free check of a pretrained encoder: pair retrieval. For N pairs of videos the encoder
// never trained on, embed view 1 (frame t1) and view 2 (frame t2), both the un-augmented centre
// square at the training size; for each i, rank the N view-2 embeddings by cosine similarity to
// view 1 of pair i. top-k = the fraction of pairs whose own view 2 is among the k nearest.
// Chance is k / N. Measured per representation (fused, RGB, depth), encoder in eval mode.
// video_top1 = the fraction whose nearest view 2 comes from the same video (sample) as view 1,
// whichever pair it is: the invariance that frame pairs of one video teach. Several pairs of
// one video lie close in time, so pair top-1 is ambiguous between them and video top-1 is not;
// its chance is Σ_v (pairs of v / N)² (video_chance).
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

std::vector<RetrievalScore> pair_retrieval(RgbdEncoder encoder, const shards::PairSource& pairs, int size,
                                           torch::Device device, std::size_t batch = 64);

}  // namespace timclr::learn
