#pragma once
// The FrameLoader of a real NTU RGB+D release: rgbd::load_rgbd_frames with the registration map of
// each sample's setup and camera.
#include "libdata/ntu/catalog.hpp"
#include "libdata/pipeline/pair_cache_builder.hpp"
#include "libdata/registration/depth_to_color.hpp"

namespace timclr::pipeline {

// Both referenced objects must outlive the loader.
FrameLoader ntu_frame_loader(const ntu::Catalog& catalog, const registration::RegistrationTable& table);

// The shard frame size for working `height`: the aspect ratio of the first usable sample whose
// video probes (no decoding; samples whose probe throws are skipped, the build records them as
// load defects), 16:9 when there is no usable sample. DataError when none of them probes.
cv::Size cache_frame_size(const ntu::Catalog& catalog, const std::vector<ntu::CatalogEntry>& entries, int height);

}  // namespace timclr::pipeline
