#include "support/pair_cache_fixture.hpp"

namespace timclr::test {

std::vector<ntu::CatalogEntry> catalog_entries(int n) {
  std::vector<ntu::CatalogEntry> out;
  for (int i = 0; i < n; ++i) {
    ntu::CatalogEntry e;
    e.id = {1 + i % 2, 1 + i % 3, 1 + i, 1, 1 + i % 60, {}};
    e.usable_frames = 60 + 7 * i;
    out.push_back(e);
  }
  return out;
}

std::vector<rgbd::RgbdFrame> encoded_frames(const ntu::CatalogEntry& e, const std::vector<long>& frames,
                                            cv::Size size) {
  std::vector<rgbd::RgbdFrame> out;
  for (long t : frames) {
    rgbd::RgbdFrame f{t, cv::Mat(size, CV_8UC3), cv::Mat(size, CV_16UC1)};
    f.rgb.forEach<cv::Vec3b>([&](cv::Vec3b& px, const int* p) {
      px = cv::Vec3b(static_cast<uchar>(t), static_cast<uchar>(e.id.performer), static_cast<uchar>(p[0] + p[1]));
    });
    f.depth = cv::Scalar(1000 + 10 * t + e.id.performer);
    out.push_back(std::move(f));
  }
  return out;
}

pipeline::PairCacheOptions small_cache_options(const std::filesystem::path& out) {
  pipeline::PairCacheOptions o;
  o.out = out;
  o.plan.delta_t = 20;
  o.plan.pairs_per_video = 3;
  o.height = 16;
  o.width = 24;
  o.shard_pairs = 4;
  o.threads = 2;
  o.registration = "defaults";
  return o;
}

std::vector<std::string> cache_digests(const std::filesystem::path& dir) {
  std::vector<std::string> out;
  for (const auto& s : shards::Manifest::load(dir).shards) out.push_back(s.digest);
  return out;
}

}  // namespace timclr::test
