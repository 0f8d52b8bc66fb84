#include "libdata/rgbd/rgbd_frames.hpp"

#include <cmath>

#include "libdata/core/error.hpp"
#include "libdata/depth/depth_frame.hpp"
#include "libdata/video/video_reader.hpp"

namespace timclr::rgbd {

cv::Size working_size(int height, cv::Size source) {
  const int width = 2 * static_cast<int>(std::lround(0.5 * height * source.width / source.height));
  return {width, height};
}

std::vector<RgbdFrame> load_rgbd_frames(const ntu::Catalog& catalog, const ntu::CatalogEntry& entry,
                                        const std::vector<long>& indices, cv::Size size,
                                        const registration::DepthToColorMap& map, int decoder_threads) {
  const std::string sample = entry.id.str();
  for (std::size_t i = 0; i < indices.size(); ++i) {
    if (indices[i] < 0 || indices[i] >= entry.usable_frames || (i && indices[i] <= indices[i - 1]))
      fail(Where::in_sample(sample, indices[i]),
           "frame indices must be ascending, unique and below the usable count " + std::to_string(entry.usable_frames));
  }
  std::vector<RgbdFrame> frames(indices.size());
  video::DecoderOptions options;
  options.threads = decoder_threads;
  options.width = size.width;
  options.height = size.height;
  video::VideoReader reader(catalog.resolve(entry.rgb).string(), options);
  std::size_t next = 0;
  const auto delivered = reader.read_frames(indices, [&](long index, const cv::Mat& rgb) {
    frames[next].index = index;
    frames[next].rgb = rgb.clone();
    ++next;
  });
  if (delivered.size() != indices.size())
    fail(Where(catalog.resolve(entry.rgb).string(), -1, indices[delivered.size()], sample),
         "video ended before this frame (" + std::to_string(delivered.size()) + " of " +
             std::to_string(indices.size()) + " asked frames delivered" +
             (delivered.empty() ? ")" : ", the last was frame " + std::to_string(delivered.back()) + ")"));
  for (auto& f : frames) {
    const cv::Mat raw = depth::read_depth_frame(catalog.resolve(entry.depth_frame_path(f.index)), sample, f.index);
    f.depth = registration::register_depth(raw, map, size);
  }
  return frames;
}

}  // namespace timclr::rgbd
