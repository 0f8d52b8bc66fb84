#include "libdata/rgbd/sequence_frames.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "libdata/core/error.hpp"
#include "libdata/core/image_header.hpp"
#include "libdata/depth/depth_frame.hpp"
#include "libdata/registration/depth_to_color.hpp"
#include "libdata/video/video_reader.hpp"

namespace timclr::rgbd {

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

std::vector<RgbdFrame> load_sequence_frames(const sequences::SequenceCatalog& catalog, const sequences::Sequence& s,
                                            const std::vector<long>& indices, cv::Size size) {
  std::vector<RgbdFrame> frames(indices.size());
  for (std::size_t i = 0; i < indices.size(); ++i) {
    if (indices[i] < 0 || indices[i] >= s.frames || (i && indices[i] <= indices[i - 1]))
      fail(Where::in_sample(s.name, indices[i]),
           "frame indices must be ascending, unique and below the sequence's " + std::to_string(s.frames));
    frames[i].index = indices[i];
  }
  if (!s.rgb_video.empty()) {
    video::DecoderOptions options;
    options.width = size.width;
    options.height = size.height;
    const auto path = catalog.resolve(s.rgb_video).string();
    video::VideoReader reader(path, options);
    std::size_t next = 0;
    const auto delivered =
        reader.read_frames(indices, [&](long, const cv::Mat& rgb) { frames[next++].rgb = rgb.clone(); });
    if (delivered.size() != indices.size())
      fail(Where(path, -1, indices[delivered.size()], s.name), "video ended before this frame");
  } else {
    for (auto& f : frames)
      f.rgb = read_rgb_frame(catalog.resolve(s.rgb_frames[static_cast<std::size_t>(f.index)]), s.name, f.index, size);
  }
  for (auto& f : frames) f.depth = depth_on_rgb_grid(catalog, s, f.index, size);
  return frames;
}

cv::Mat depth_on_rgb_grid(const sequences::SequenceCatalog& catalog, const sequences::Sequence& s, long frame,
                          cv::Size size) {
  if (frame < 0 || frame >= s.frames)
    fail(Where::in_sample(s.name, frame), "frame outside the sequence's " + std::to_string(s.frames) + " frames");
  const auto path = catalog.resolve(s.depth_frames[static_cast<std::size_t>(frame)]);
  cv::Mat raw = depth::read_depth_frame(path, s.name, frame, {});
  if (raw.size() != s.depth_size)
    fail(Where(path.string(), -1, frame, s.name),
         "depth frame is " + std::to_string(raw.cols) + "x" + std::to_string(raw.rows) + ", the sequence's first is " +
             std::to_string(s.depth_size.width) + "x" + std::to_string(s.depth_size.height));
  if (catalog.depth_scale_mm != 1.0)
    raw.convertTo(raw, CV_16U, catalog.depth_scale_mm);  // rounds, saturates; 0 stays 0
  if (catalog.registration.kind == "registered") {
    cv::Mat out;
    cv::resize(raw, out, size, 0, 0, cv::INTER_NEAREST);
    return out;
  }
  return registration::register_depth(raw, sequences::depth_map(catalog), size, s.rgb_size);
}

}  // namespace timclr::rgbd
