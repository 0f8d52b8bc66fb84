#include "liblearn/pretrain/pair_sources.hpp"

#include "libdata/core/files.hpp"

namespace timclr::learn {

shards::PairRecord SameFramePairs::read(std::size_t i) const {
  auto r = base_.read(i);
  r.rgb[1] = r.rgb[0];
  r.depth[1] = r.depth[0];
  r.meta.t2 = r.meta.t1;
  return r;
}

bool held_out(const std::string& sample, double fraction) {
  if (fraction <= 0) return false;
  const auto digest = bytes_digest("holdout:" + sample);
  const double u =
      static_cast<double>(std::stoull(digest.substr(0, 13), nullptr, 16)) / static_cast<double>(1ULL << 52);
  return u < fraction;
}

}  // namespace timclr::learn
