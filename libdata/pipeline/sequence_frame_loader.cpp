#include "libdata/pipeline/sequence_frame_loader.hpp"

#include <map>
#include <memory>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "libdata/core/error.hpp"
#include "libdata/core/image_header.hpp"
#include "libdata/video/video_reader.hpp"

namespace timclr::pipeline {

namespace {

cv::Mat read_rgb_frame(const std::filesystem::path& path, const std::string& sample, long frame, cv::Size size) {
  const Where where(path.string(), -1, frame, sample);
  check_image_header(path, where);  // before the decoder allocates by the header
  const cv::Mat bgr = cv::imread(path.string(), cv::IMREAD_COLOR);
  if (bgr.empty()) fail(where, "cannot read the RGB frame (missing, or not an image OpenCV decodes)");
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  if (rgb.size() != size) cv::resize(rgb, rgb, size, 0, 0, cv::INTER_AREA);
  return rgb;
}

}  // namespace

FrameLoader sequence_frame_loader(const sequences::SequenceCatalog& catalog) {
  // By sample key, built once: a lookup per sample must not hash every sequence's name again.
  auto by_key = std::make_shared<std::map<std::string, const sequences::Sequence*>>();
  for (const auto& s : catalog.sequences) (*by_key)[sequences::sample_key(s.name)] = &s;
  return [&catalog, by_key](const ntu::CatalogEntry& entry, const std::vector<long>& indices, cv::Size size) {
    const auto it = by_key->find(entry.id.str());
    if (it == by_key->end()) fail(Where::in_sample(entry.id.str()), "not in the sequence catalog");
    const auto* s = it->second;
    std::vector<rgbd::RgbdFrame> frames(indices.size());
    for (std::size_t i = 0; i < indices.size(); ++i) {
      if (indices[i] < 0 || indices[i] >= s->frames || (i && indices[i] <= indices[i - 1]))
        fail(Where::in_sample(s->name, indices[i]),
             "frame indices must be ascending, unique and below the sequence's " + std::to_string(s->frames));
      frames[i].index = indices[i];
    }
    if (!s->rgb_video.empty()) {
      video::DecoderOptions options;
      options.width = size.width;
      options.height = size.height;
      const auto path = catalog.resolve(s->rgb_video).string();
      video::VideoReader reader(path, options);
      std::size_t next = 0;
      const auto delivered =
          reader.read_frames(indices, [&](long, const cv::Mat& rgb) { frames[next++].rgb = rgb.clone(); });
      if (delivered.size() != indices.size())
        fail(Where(path, -1, indices[delivered.size()], s->name), "video ended before this frame");
    } else {
      for (auto& f : frames)
        f.rgb =
            read_rgb_frame(catalog.resolve(s->rgb_frames[static_cast<std::size_t>(f.index)]), s->name, f.index, size);
    }
    for (auto& f : frames) f.depth = sequences::depth_on_rgb_grid(catalog, *s, f.index, size);
    return frames;
  };
}

cv::Size sequence_frame_size(const sequences::SequenceCatalog& catalog, int height) {
  if (catalog.sequences.empty()) fail("the sequence catalog holds no usable sequence");
  return rgbd::working_size(height, catalog.sequences.front().rgb_size);
}

}  // namespace timclr::pipeline
