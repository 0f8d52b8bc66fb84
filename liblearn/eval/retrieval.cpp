#include "liblearn/eval/retrieval.hpp"

#include <map>

#include "libdata/augment/view_transform.hpp"
#include "libdata/batches/pair_batch_iterator.hpp"
#include "libdata/core/error.hpp"

namespace timclr::learn {

namespace F = torch::nn::functional;

Matcher encoder_matcher(RgbdEncoder encoder, torch::Device device) {
  encoder->to(device);
  encoder->eval();
  Matcher m;
  m.name = "encoder";
  m.features = [encoder, device](const torch::Tensor& rgb, const torch::Tensor& depth) mutable {
    const auto reps = encoder->forward(rgb.to(device), depth.to(device));
    return std::array<torch::Tensor, 3>{reps.rgbd.cpu(), reps.rgb.cpu(), reps.depth.cpu()};
  };
  m.similarity = [](const torch::Tensor& a, const torch::Tensor& b) {
    return torch::mm(F::normalize(a, F::NormalizeFuncOptions().dim(1)),
                     F::normalize(b, F::NormalizeFuncOptions().dim(1)).t());
  };
  return m;
}

Matcher thumbnail_matcher() {
  Matcher m;
  m.name = "thumbnail";
  m.features = [](const torch::Tensor& rgb, const torch::Tensor& depth) {
    // Area averaging to 8x8, as cv::resize's INTER_AREA for sides that are multiples of 8.
    const auto pool = [](const torch::Tensor& x) {
      return F::adaptive_avg_pool2d(x, F::AdaptiveAvgPool2dFuncOptions({8, 8})).flatten(1);
    };
    const auto r = pool(rgb), d = pool(depth);
    // For rgbd each modality's thumbnail is centred and scaled to unit length first: RGB's
    // ImageNet-normalised values are ten times depth's, and would otherwise decide alone.
    const auto unit = [](const torch::Tensor& x) {
      return F::normalize(x - x.mean(1, true), F::NormalizeFuncOptions().dim(1));
    };
    return std::array<torch::Tensor, 3>{torch::cat({unit(r), unit(d)}, 1), r, d};
  };
  m.similarity = [](const torch::Tensor& a, const torch::Tensor& b) {
    const auto aa = a.pow(2).sum(1, true), bb = b.pow(2).sum(1, true);
    return -(aa + bb.t() - 2 * torch::mm(a, b.t()));
  };
  return m;
}

Matcher histogram_matcher() {
  Matcher m;
  m.name = "histogram";
  m.features = [](const torch::Tensor& rgb, const torch::Tensor& depth) {
    const auto n = rgb.size(0);
    const auto mean = torch::tensor({augment::kImagenetMean[0], augment::kImagenetMean[1], augment::kImagenetMean[2]})
                          .view({1, 3, 1, 1});
    const auto std = torch::tensor({augment::kImagenetStd[0], augment::kImagenetStd[1], augment::kImagenetStd[2]})
                         .view({1, 3, 1, 1});
    const auto colour = (rgb * std + mean).clamp(0, 1);
    const auto q = (colour * 8).floor().clamp(0, 7).to(torch::kLong);  // [B,3,S,S]
    const auto rgb_bin = (q.select(1, 0) * 64 + q.select(1, 1) * 8 + q.select(1, 2)).flatten(1);
    const auto depth_bin = (depth.select(1, 0) * 64).floor().clamp(0, 63).to(torch::kLong).flatten(1);
    const auto histogram = [n](const torch::Tensor& bins, std::int64_t k) {
      auto h = torch::zeros({n, k}, torch::kFloat);
      h.scatter_add_(1, bins, torch::ones(bins.sizes(), torch::kFloat));
      return h / static_cast<double>(bins.size(1));
    };
    const auto r = histogram(rgb_bin, 512), d = histogram(depth_bin, 64);
    return std::array<torch::Tensor, 3>{torch::cat({r, d}, 1), r, d};
  };
  m.similarity = [](const torch::Tensor& a, const torch::Tensor& b) {
    std::vector<torch::Tensor> rows;
    for (std::int64_t i = 0; i < a.size(0); i += 32) {
      const auto chunk = a.narrow(0, i, std::min<std::int64_t>(32, a.size(0) - i));
      rows.push_back(torch::minimum(chunk.unsqueeze(1), b.unsqueeze(0)).sum(2));
    }
    return torch::cat(rows);
  };
  return m;
}

std::vector<std::vector<RetrievalScore>> pair_retrieval(const std::vector<Matcher>& matchers,
                                                        const shards::PairSource& pairs, int size, std::size_t batch) {
  if (pairs.size() < 2)
    throw DataError("pair retrieval needs at least 2 held-out pairs, got " + std::to_string(pairs.size()));
  batches::BatchConfig config;
  config.batch_size = std::min(batch, pairs.size());
  config.drop_last = false;
  config.threads = 1;
  config.augment = augment::AugmentConfig::for_mode("natural-only");
  config.augment.size = size;
  batches::AugmentedBatchIterator it(pairs, config);
  torch::NoGradGuard no_grad;
  const char* names[] = {"rgbd", "rgb", "depth"};
  // feats[matcher][representation][view]: one tensor per batch.
  std::vector<std::array<std::array<std::vector<torch::Tensor>, 2>, 3>> feats(matchers.size());
  std::vector<std::int64_t> video;  // per pair, in order: an index per distinct sample
  std::map<std::string, std::int64_t> video_ids;
  while (auto b = it.next()) {
    const auto n = static_cast<std::int64_t>(b->size());
    for (const auto& m : b->meta)
      video.push_back(video_ids.emplace(m.sample, static_cast<std::int64_t>(video_ids.size())).first->second);
    for (int v = 0; v < 2; ++v) {
      const auto rgb = torch::from_blob(b->views[v].rgb.data(), {n, 3, size, size});
      const auto depth = torch::from_blob(b->views[v].depth.data(), {n, 1, size, size});
      for (std::size_t k = 0; k < matchers.size(); ++k) {
        const auto reps = matchers[k].features(rgb, depth);
        for (int r = 0; r < 3; ++r) feats[k][r][v].push_back(reps[r].contiguous().clone());
      }
    }
  }
  const auto videos = torch::tensor(video, torch::kLong);
  const auto counts = torch::bincount(videos).to(torch::kDouble);
  const double chance = (counts / counts.sum()).pow(2).sum().item<double>();
  std::vector<std::vector<RetrievalScore>> out(matchers.size());
  for (std::size_t k = 0; k < matchers.size(); ++k)
    for (int r = 0; r < 3; ++r) {
      const auto sim = matchers[k].similarity(torch::cat(feats[k][r][0]), torch::cat(feats[k][r][1]));
      const auto n = sim.size(0);
      const auto own = sim.diagonal().unsqueeze(1);
      // Rank of the own view 2: how many candidates score higher, plus half of those that tie with
      // it (a mid-rank: a matcher that scores every candidate alike, as the thumbnail of a flat
      // view does, ranks its pair in the middle, not first).
      const auto rank = (sim > own).sum(1).to(torch::kDouble) + ((sim == own).sum(1).to(torch::kDouble) - 1) / 2;
      RetrievalScore s;
      s.representation = names[r];
      s.candidates = static_cast<std::size_t>(n);
      s.top1 = (rank < 1).to(torch::kDouble).mean().item<double>();
      s.top5 = (rank < 5).to(torch::kDouble).mean().item<double>();
      // The nearest view 2 (the first of tied ones) and whether it is of the same video.
      s.video_top1 = (videos.index_select(0, sim.argmax(1)) == videos).to(torch::kDouble).mean().item<double>();
      s.video_chance = chance;
      out[k].push_back(s);
    }
  return out;
}

std::vector<RetrievalScore> pair_retrieval(RgbdEncoder encoder, const shards::PairSource& pairs, int size,
                                           torch::Device device, std::size_t batch) {
  return pair_retrieval({encoder_matcher(std::move(encoder), device)}, pairs, size, batch).front();
}

}  // namespace timclr::learn
