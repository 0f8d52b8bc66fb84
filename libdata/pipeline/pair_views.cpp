#include "libdata/pipeline/pair_views.hpp"

#include "libdata/augment/view_transform.hpp"

namespace timclr::pipeline {

void encode_views(const shards::PairRecord& pair, int views, const augment::AugmentConfig& config, std::uint64_t seed,
                  std::uint64_t plan_pair, int deflate_level, shards::EncodedPair& out) {
  std::vector<cv::Mat> rgb, depth;
  for (int v = 0; v < views; ++v) {
    for (int k = 0; k < 2; ++k) {
      const augment::StreamKey key{seed, static_cast<std::uint64_t>(v), plan_pair, static_cast<std::uint64_t>(k)};
      const augment::ViewParams params = config.augment ? augment::draw_view_params(config, key, pair.rgb[k].size())
                                                        : augment::natural_view_params(pair.rgb[k].size());
      augment::View view = augment::apply_view(params, config, pair.rgb[k], pair.depth[k]);
      rgb.push_back(std::move(view.rgb));
      depth.push_back(std::move(view.depth));
    }
  }
  out.view_rgb = shards::encode_chunk(rgb, deflate_level);
  out.view_depth = shards::encode_chunk(depth, deflate_level);
}

}  // namespace timclr::pipeline
