// Fixture: an InOutDoor People (IOD) tree; boxes are written in FULL-HD pixels even for the
// qHD images, the trap every loader has to rescale (schemas/source-formats.md "InOutDoor People").
#include <cstdio>
#include <map>

#include "libdata/annotations/formats/opencv_yaml.hpp"
#include "libdata/core/files.hpp"
#include "libdata/synth/detection_common.hpp"
#include "libdata/synth/detection_synth.hpp"

namespace timclr::synth {

using namespace annotations;  // NOLINT: the generators write and return annotations' records

Dataset synth_iod(const DetectionSynthOptions& o) {
  using namespace detection_detail;
  const int width = o.full_hd ? 1920 : 960, height = o.full_hd ? 1080 : 540;
  const int scale = 1920 / width;  // file coordinates = image coordinates * scale
  const std::string rgb_dir = o.full_hd ? "Images/" : "ImagesQhd/";
  const std::string jet_dir = o.full_hd ? "DepthJet/" : "DepthJetQhd/";
  Dataset truth;
  truth.name = "iod";
  truth.root = o.out;
  truth.ensure_category("person");
  SplitMix64 rng(o.seed);
  std::map<std::string, std::vector<std::string>> lists;
  for (int i = 0; i < o.images; ++i) {
    const int seq = i * 4 / std::max(1, o.images);
    char stem[64];
    std::snprintf(stem, sizeof stem, "frame_%06d", i);
    const std::string png = std::string(stem) + ".png";
    const int count = i % 4 == 3 ? 0 : 1 + i % std::max(1, o.max_figures);
    const Scene scene = o.write_images ? render_scene({width, height}, count, rng)
                                       : Scene{{}, {}, layout_figures({width, height}, count, rng)};
    Image image;
    image.rgb = rgb_dir + png;
    image.depth = "Depth/" + png;
    image.depth_jet = jet_dir + png;
    image.width = width;
    image.height = height;
    image.group = "seq" + std::to_string(seq);
    if (o.write_images) {
      write_png(o.out / image.rgb, scene.rgb);
      write_png(o.out / image.depth, scene.depth);
      write_png(o.out / image.depth_jet, depth_jet(scene.depth));
    }
    FrameAnnotation file{png, 1920, 1080, {}};
    const std::string yml = "Annotations/" + std::string(stem) + ".yml";
    std::vector<Annotation> boxes;
    for (const auto& f : scene.figures) {
      Annotation a;
      a.category_id = 1;
      a.x = f.box.x, a.y = f.box.y, a.w = f.box.width, a.h = f.box.height;
      a.depth_m = f.depth_mm / 1000.0;
      a.source_file = yml;
      file.objects.push_back(
          {"person", a.x * scale, a.y * scale, (a.x + a.w) * scale, (a.y + a.h) * scale, a.depth_m, -1});
      boxes.push_back(a);
    }
    write_text(o.out / yml, write_opencv_annotation(file));
    lists["seq" + std::to_string(seq)].push_back(stem);
    truth.add_image(std::move(image), std::move(boxes));
  }
  write_image_sets(o.out / "ImageSets", lists);
  return truth;
}

}  // namespace timclr::synth
