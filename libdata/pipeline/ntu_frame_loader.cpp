#include "libdata/pipeline/ntu_frame_loader.hpp"

#include <string>

#include "libdata/core/error.hpp"
#include "libdata/rgbd/rgbd_frames.hpp"
#include "libdata/video/video_reader.hpp"

namespace timclr::pipeline {

FrameLoader ntu_frame_loader(const ntu::Catalog& catalog, const registration::RegistrationTable& table) {
  return [&catalog, &table](const ntu::CatalogEntry& entry, const std::vector<long>& frames, cv::Size size) {
    // One decoder thread per video: the pipeline already decodes one video per core.
    return rgbd::load_rgbd_frames(catalog, entry, frames, size, table.for_sample(entry.id), 1);
  };
}

cv::Size cache_frame_size(const ntu::Catalog& catalog, const std::vector<ntu::CatalogEntry>& entries, int height) {
  std::string first_error;
  for (const auto& e : entries) {
    if (!e.usable() || e.rgb.empty()) continue;
    try {
      const video::VideoInfo info = video::probe_video(catalog.resolve(e.rgb).string());
      return rgbd::working_size(height, {info.width, info.height});
    } catch (const DataError& error) {
      // A broken video is recorded as a load defect when the build reaches it; try the next.
      if (first_error.empty()) first_error = error.what();
    }
  }
  if (!first_error.empty())
    fail("cannot choose the shard frame size: no usable sample's RGB video can be probed (first failure: " +
         first_error + ")");
  return rgbd::working_size(height);
}

}  // namespace timclr::pipeline
