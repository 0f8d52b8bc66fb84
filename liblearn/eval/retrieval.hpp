#pragma once
// A label-free check of a pretrained encoder: pair retrieval. For N pairs of videos the encoder
// never trained on, embed view 1 (frame t1) and view 2 (frame t2), both the un-augmented centre
// square at the training size; for each i, rank the N view-2 embeddings by cosine similarity to
// view 1 of pair i. top-k = the fraction of pairs whose own view 2 is among the k nearest.
// Chance is k / N. Measured per representation (fused, RGB, depth), encoder in eval mode.
#include <string>
#include <vector>

#include <torch/torch.h>

#include "libdata/shards/pair_record.hpp"
#include "liblearn/backbones/rgbd_encoder.hpp"

namespace timclr::learn {

struct RetrievalScore {
  std::string representation;  // rgbd | rgb | depth
  double top1 = 0, top5 = 0;
  std::size_t candidates = 0;
};

std::vector<RetrievalScore> pair_retrieval(RgbdEncoder encoder, const shards::PairSource& pairs, int size,
                                           torch::Device device, std::size_t batch = 64);

}  // namespace timclr::learn
