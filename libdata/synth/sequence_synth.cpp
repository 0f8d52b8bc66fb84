#include "libdata/synth/sequence_synth.hpp"

#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/random.hpp"
#include "libdata/registration/depth_to_color.hpp"
#include "libdata/synth/ntu_scene.hpp"
#include "libdata/synth/ntu_synth.hpp"
#include "libdata/synth/video_encoder.hpp"

namespace timclr::synth {

namespace fs = std::filesystem;

namespace {

void write_png(const fs::path& path, const cv::Mat& image, const std::string& sample, int frame) {
  fs::create_directories(path.parent_path());
  cv::Mat out = image;
  if (image.type() == CV_8UC3) cv::cvtColor(image, out, cv::COLOR_RGB2BGR);
  if (!cv::imwrite(path.string(), out, {cv::IMWRITE_PNG_COMPRESSION, 1}))
    fail(Where(path.string(), -1, frame, sample), "cannot write the frame");
}

std::string numbered(const char* prefix, int n) {
  char name[48];
  std::snprintf(name, sizeof name, "%s%06d.png", prefix, n);
  return name;
}

}  // namespace

std::vector<std::string> generate_sequences(const SequenceSynthOptions& o) {
  if (o.layout != "frames" && o.layout != "video" && o.layout != "tum")
    fail("synth sequences: --layout must be frames, video or tum");
  if (o.sequences < 1 || o.sequences > 1000) fail("synth sequences: --sequences must be in 1..1000");
  if (o.frames < 2 || o.frames > 100000) fail("synth sequences: --frames must be in 2..100000");
  if (o.rgb_size.width < 32 || o.rgb_size.height < 32 || o.rgb_size.width % 2 || o.rgb_size.height % 2 ||
      o.rgb_size.width > 4096 || o.rgb_size.height > 4096)
    fail("synth sequences: --size must be even, between 32x32 and 4096x4096");
  const cv::Size depth_size = o.depth_size.area() > 0 ? o.depth_size : o.rgb_size;
  fs::create_directories(o.out);
  std::vector<std::string> names;
  for (int k = 0; k < o.sequences; ++k) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "room%02d_take%d", k / 2 + 1, k % 2 + 1);
    const std::string name = buf;
    names.push_back(name);
    const auto id = ntu::SampleId::named(name);
    const auto motions = draw_motions(id, o.seed);
    registration::DepthToColorMap map;
    map.affine = synth_depth_to_color(1 + k % 3, 1 + k % 2, o.seed);
    SceneRenderer scene(map.affine, o.rgb_size, hash_keys(o.seed, hash_string(name)));
    std::unique_ptr<VideoEncoder> encoder;
    if (o.layout == "video")
      encoder =
          std::make_unique<VideoEncoder>((o.out / (name + "_rgb.avi")).string(), o.rgb_size.width, o.rgb_size.height);
    std::ostringstream rgb_list, depth_list;
    rgb_list << "# color images\n# file: '" << name << "'\n# timestamp filename\n";
    depth_list << "# depth maps\n# file: '" << name << "'\n# timestamp filename\n";
    cv::Mat rgb, depth;
    for (int f = 0; f < o.frames; ++f) {
      std::vector<Pose> poses;
      for (const auto& m : motions) poses.push_back(pose_at(m, f / 30.0));
      KeyedRandom lr(hash_keys(o.seed, hash_string(name), static_cast<std::uint64_t>(f), 0x11647));
      Lighting light;
      light.level = lr.uniform(0.75, 1.0);
      light.sweep = lr.uniform(0.0, 0.15);
      light.phase = lr.uniform(0.0, 2 * M_PI);
      scene.render(poses, motions, light, rgb, depth);
      // Registered depth: the 512x424 map warped onto the RGB grid (as a camera driver's
      // "registered" mode delivers it), then at its own resolution.
      cv::Mat on_rgb = registration::register_depth(depth, map, o.rgb_size);
      if (depth_size != o.rgb_size) cv::resize(on_rgb, on_rgb, depth_size, 0, 0, cv::INTER_NEAREST);
      if (o.layout == "frames") {
        write_png(o.out / name / "rgb" / numbered("frame_", f + 1), rgb, name, f);
        write_png(o.out / name / "depth" / numbered("frame_", f + 1), on_rgb, name, f);
      } else if (o.layout == "video") {
        encoder->write(rgb);
        write_png(o.out / (name + "_depth") / numbered("", f + 1), on_rgb, name, f);
      } else {
        const double t = 1305031102.0 + f / 30.0;
        const double td = t + 0.001 * static_cast<double>(lr.modulo(9)) - 0.004;
        std::ostringstream ts, tds;
        ts << std::fixed << std::setprecision(6) << t;
        tds << std::fixed << std::setprecision(6) << td;
        write_png(o.out / name / "rgb" / (ts.str() + ".png"), rgb, name, f);
        rgb_list << ts.str() << " rgb/" << ts.str() << ".png\n";
        if (f % 20 != 7) {
          cv::Mat units;
          on_rgb.convertTo(units, CV_16U, 5.0);  // 5000 per metre
          write_png(o.out / name / "depth" / (tds.str() + ".png"), units, name, f);
          depth_list << tds.str() << " depth/" << tds.str() << ".png\n";
        }
      }
    }
    if (encoder) encoder->finish();
    if (o.layout == "tum") {
      write_file_atomic(o.out / name / "rgb.txt", rgb_list.str());
      write_file_atomic(o.out / name / "depth.txt", depth_list.str());
    }
  }
  return names;
}

}  // namespace timclr::synth
