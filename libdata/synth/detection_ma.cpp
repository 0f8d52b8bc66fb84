// Fixture: a Mobility Aids (MA) tree in its release layout (schemas/source-formats.md "Mobility Aids").
#include <cstdio>
#include <map>

#include "libdata/annotations/formats/opencv_yaml.hpp"
#include "libdata/core/files.hpp"
#include "libdata/synth/detection_common.hpp"
#include "libdata/synth/detection_synth.hpp"

namespace timclr::synth {

using namespace annotations;  // NOLINT: the generators write and return annotations' records

namespace {

constexpr int kWidth = 960, kHeight = 540;  // Kinect v2 qHD
constexpr int kSequences = 7;
// Names as they appear in the files: old frames say `pedestrian`, which the importer reads as
// `person`.
const char* const kWritten[] = {"pedestrian", "person", "crutches", "walking_frame", "wheelchair", "push_wheelchair"};

// Sequences 1-2 train, 3 is TestSet1, 4-7 are TestSet2_seq1..4.
std::vector<std::string> lists_of(int seq) {
  if (seq <= 2) return {"TrainSet_RGB", "TrainSet_DepthJet"};
  if (seq == 3) return {"TestSet1"};
  return {"TestSet2_seq" + std::to_string(seq - 3)};
}

std::vector<std::string> tags_of(int seq) {
  if (seq <= 2) return {"imageset:TrainSet_DepthJet", "imageset:TrainSet_RGB"};  // lists are read in name order
  return {seq == 3 ? "testset:TS1" : "testset:TS2"};
}

}  // namespace

Dataset synth_ma(const DetectionSynthOptions& o) {
  using namespace detection_detail;
  Dataset truth;
  truth.name = "ma";
  truth.root = o.out;
  for (const char* c : {"person", "crutches", "walking_frame", "wheelchair", "push_wheelchair"})
    truth.ensure_category(c);
  SplitMix64 rng(o.seed);
  std::map<std::string, std::vector<std::string>> lists;
  std::size_t written_name = 0;
  int box_number = 0;  // the ids add_image gives: 1, 2, ... over the whole fixture
  for (int i = 0; i < o.images; ++i) {
    const int seq = 1 + i * kSequences / std::max(1, o.images);
    char stem[64];
    std::snprintf(stem, sizeof stem, "seq%d_%06d", seq, i);
    const std::string png = std::string(stem) + ".png";
    const int count = i % 5 == 4 ? 0 : 1 + i % std::max(1, o.max_figures);
    const Scene scene = o.write_images ? render_scene({kWidth, kHeight}, count, rng)
                                       : Scene{{}, {}, layout_figures({kWidth, kHeight}, count, rng)};
    Image image;
    image.rgb = "Images_RGB/" + png;
    image.depth = "Images_Depth/" + png;
    image.depth_jet = "Images_DepthJet/" + png;
    image.width = kWidth;
    image.height = kHeight;
    image.group = "seq" + std::to_string(seq);
    image.tags = tags_of(seq);
    if (o.write_images) {
      write_png(o.out / image.rgb, scene.rgb);
      write_png(o.out / image.depth, scene.depth);
      write_png(o.out / image.depth_jet, depth_jet(scene.depth));
    }
    FrameAnnotation file{png, kWidth, kHeight, {}};
    const std::string yml = "Annotations_RGB/" + std::string(stem) + ".yml";
    std::vector<Annotation> boxes;
    for (const auto& f : scene.figures) {
      const std::string name = kWritten[written_name++ % 6];
      Annotation a;
      a.category_id = truth.ensure_category(name == "pedestrian" ? "person" : name);
      a.x = f.box.x, a.y = f.box.y, a.w = f.box.width, a.h = f.box.height;
      if (++box_number % 3 != 0) a.depth_m = f.depth_mm / 1000.0;  // every third box: depth -1 (unknown)
      a.source_file = yml;
      FrameObject obj{name, a.x, a.y, a.x + a.w, a.y + a.h, a.depth_m, -1};
      file.objects.push_back(obj);
      boxes.push_back(a);
    }
    write_text(o.out / yml, write_opencv_annotation(file));
    for (const auto& l : lists_of(seq)) lists[l].push_back(stem);
    truth.add_image(std::move(image), std::move(boxes));
  }
  for (const char* l : {"TrainSet_RGB", "TrainSet_DepthJet", "TestSet1", "TestSet2_seq1", "TestSet2_seq2",
                        "TestSet2_seq3", "TestSet2_seq4"})
    lists[l];  // every list exists, even when a small fixture leaves it empty
  write_image_sets(o.out / "ImageSets", lists);
  write_file_atomic(o.out / "camera_calibration.txt",
                    "# synthetic Kinect v2 qHD intrinsics\nfx 540.686\nfy 540.686\ncx 479.75\ncy 269.75\n");
  return truth;
}

}  // namespace timclr::synth
