#include "liblearn/eval/retrieval.hpp"

#include "libdata/batches/pair_batch_iterator.hpp"
#include "libdata/core/error.hpp"

#include <map>

namespace timclr::learn {

std::vector<RetrievalScore> pair_retrieval(RgbdEncoder encoder, const shards::PairSource& pairs, int size,
                                           torch::Device device, std::size_t batch) {
  if (pairs.size() < 2)
    throw DataError("pair retrieval needs at least 2 held-out pairs, got " + std::to_string(pairs.size()));
  batches::BatchConfig config;
  config.batch_size = std::min(batch, pairs.size());
  config.drop_last = false;
  config.threads = 1;
  config.augment = augment::AugmentConfig::for_mode("natural-only");
  config.augment.size = size;
  batches::AugmentedBatchIterator it(pairs, config);
  encoder->to(device);
  encoder->eval();
  torch::NoGradGuard no_grad;
  const char* names[] = {"rgbd", "rgb", "depth"};
  std::vector<torch::Tensor> feats[3][2];
  std::vector<std::int64_t> video;  // per pair, in order: an index per distinct sample
  std::map<std::string, std::int64_t> video_ids;
  while (auto b = it.next()) {
    const auto n = static_cast<std::int64_t>(b->size());
    for (const auto& m : b->meta)
      video.push_back(video_ids.emplace(m.sample, static_cast<std::int64_t>(video_ids.size())).first->second);
    for (int v = 0; v < 2; ++v) {
      const auto rgb = torch::from_blob(b->views[v].rgb.data(), {n, 3, size, size}).to(device);
      const auto depth = torch::from_blob(b->views[v].depth.data(), {n, 1, size, size}).to(device);
      const auto reps = encoder->forward(rgb, depth);
      feats[0][v].push_back(reps.rgbd.cpu());
      feats[1][v].push_back(reps.rgb.cpu());
      feats[2][v].push_back(reps.depth.cpu());
    }
  }
  const auto videos = torch::tensor(video, torch::kLong);
  const auto counts = torch::bincount(videos).to(torch::kDouble);
  const double chance = (counts / counts.sum()).pow(2).sum().item<double>();
  std::vector<RetrievalScore> out;
  for (int r = 0; r < 3; ++r) {
    namespace F = torch::nn::functional;
    const auto a = F::normalize(torch::cat(feats[r][0]), F::NormalizeFuncOptions().dim(1));
    const auto c = F::normalize(torch::cat(feats[r][1]), F::NormalizeFuncOptions().dim(1));
    const auto sim = torch::mm(a, c.t());
    const auto n = sim.size(0);
    const auto own = sim.diagonal().unsqueeze(1);
    // Rank of the own view 2 = how many candidates score strictly higher (ties count in its favour).
    const auto rank = (sim > own).sum(1);
    RetrievalScore s;
    s.representation = names[r];
    s.candidates = static_cast<std::size_t>(n);
    s.top1 = (rank < 1).to(torch::kDouble).mean().item<double>();
    s.top5 = (rank < 5).to(torch::kDouble).mean().item<double>();
    s.video_top1 = (videos.index_select(0, sim.argmax(1)) == videos).to(torch::kDouble).mean().item<double>();
    s.video_chance = chance;
    out.push_back(s);
  }
  return out;
}

}  // namespace timclr::learn
