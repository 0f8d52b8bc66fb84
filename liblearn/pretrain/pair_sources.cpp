#include "liblearn/pretrain/pair_sources.hpp"

#include <algorithm>

#include "libdata/core/files.hpp"

namespace timclr::learn {

shards::PairRecord SameFramePairs::read(std::size_t i) const {
  auto r = base_.read(i);
  r.rgb[1] = r.rgb[0];
  r.depth[1] = r.depth[0];
  r.meta.t2 = r.meta.t1;
  return r;
}

double holdout_draw(const std::string& sample) {
  const auto digest = bytes_digest("holdout:" + sample);
  return static_cast<double>(std::stoull(digest.substr(0, 13), nullptr, 16)) / static_cast<double>(1ULL << 52);
}

bool held_out(const std::string& sample, double fraction) { return fraction > 0 && holdout_draw(sample) < fraction; }

std::set<std::string> held_out_videos(const std::set<std::string>& videos, double fraction) {
  std::set<std::string> held;
  for (const auto& v : videos)
    if (held_out(v, fraction)) held.insert(v);
  if (held.empty() && fraction > 0 && videos.size() >= 2) {
    const auto lowest = std::min_element(videos.begin(), videos.end(), [](const std::string& a, const std::string& b) {
      return holdout_draw(a) < holdout_draw(b);
    });
    held.insert(*lowest);
  }
  return held;
}

}  // namespace timclr::learn
