// Fixture generators: exact on-disk forms (OpenCV's own YAML text, 16-bit depth, full-HD IOD
// coordinates) and boxes that match the drawn figures.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "libdata/annotations/figure.hpp"
#include "libdata/annotations/formats/opencv_yaml.hpp"
#include "libdata/core/files.hpp"
#include "libdata/synth/detection_synth.hpp"
#include "support/test_support.hpp"

namespace an = timclr::annotations;
namespace synth = timclr::synth;
using timclr::test::ScratchDir;

namespace {

synth::DetectionSynthOptions options(const ScratchDir& dir, int images, bool write_images = true) {
  synth::DetectionSynthOptions o;
  o.out = dir.path();
  o.images = images;
  o.write_images = write_images;
  return o;
}

std::string opencv_writes(const an::FrameAnnotation& a) {
  cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "annotation"
     << "{"
     << "filename" << a.filename << "size"
     << "{"
     << "width" << a.width << "height" << a.height << "}";
  if (!a.objects.empty()) {
    fs << "object"
       << "[";
    for (const auto& o : a.objects) {
      fs << "{"
         << "name" << o.name << "bndbox"
         << "{"
         << "xmin" << static_cast<int>(o.xmin) << "ymin" << static_cast<int>(o.ymin) << "xmax"
         << static_cast<int>(o.xmax) << "ymax" << static_cast<int>(o.ymax);
      if (o.depth_m)
        fs << "depth" << *o.depth_m;
      else
        fs << "depth" << -1;
      fs << "}"
         << "}";
    }
    fs << "]";
  }
  fs << "}";
  return fs.releaseAndGetString();
}

}  // namespace

TEST(AnnotationsSynth, YamlTextIsByteForByteWhatOpenCvWrites) {
  an::FrameAnnotation a{"seq1_000003.png", 960, 540, {}};
  a.objects.push_back({"pedestrian", 10, 20, 110, 300, 2.345, -1});
  a.objects.push_back({"push_wheelchair", 400, 30, 520, 500, std::nullopt, -1});
  EXPECT_EQ(an::write_opencv_annotation(a), opencv_writes(a));
}

TEST(AnnotationsSynth, FrameWithoutBoxesHasNoObjectKeyLikeOpenCv) {
  const an::FrameAnnotation a{"seq1_000004.png", 960, 540, {}};
  const std::string text = an::write_opencv_annotation(a);
  EXPECT_EQ(text, opencv_writes(a));
  EXPECT_EQ(text.find("object"), std::string::npos);
  EXPECT_EQ(text.rfind("%YAML:1.0\n", 0), 0u);
}

TEST(AnnotationsSynth, FigureBoxIsTheExactExtentOfItsDepthPixels) {
  timclr::SplitMix64 rng(5);
  const an::Scene s = an::render_scene({640, 480}, 3, rng);
  const an::Scene empty = an::render_scene({640, 480}, 0, rng);  // the same background, no figures
  ASSERT_EQ(s.figures.size(), 3u);
  for (const auto& f : s.figures) {
    const cv::Mat mask = (s.depth == f.depth_mm) & (s.depth != empty.depth);
    std::vector<cv::Point> points;
    cv::findNonZero(mask, points);
    ASSERT_FALSE(points.empty());
    EXPECT_EQ(cv::boundingRect(points), f.box);
  }
}

TEST(AnnotationsSynth, BodyPartsCoverTheFigureBox) {
  const cv::Rect box(100, 50, 90, 200);
  cv::Rect all;
  for (const auto& p : an::body_parts(box)) all = all.area() ? (all | p.box) : p.box;
  EXPECT_EQ(all, box);
  EXPECT_EQ(an::body_parts(box).size(), 10u);
}

TEST(AnnotationsSynth, MaTreeHasTheReleaseLayout) {
  ScratchDir dir("ann-synth");
  const auto o = options(dir, 7);
  const an::Dataset truth = synth::synth_ma(o);
  for (const char* p : {"Images_RGB/seq1_000000.png", "Images_Depth/seq1_000000.png", "Images_DepthJet/seq1_000000.png",
                        "Annotations_RGB/seq1_000000.yml", "ImageSets/TestSet1.txt", "ImageSets/TestSet2_seq4.txt",
                        "ImageSets/TrainSet_RGB.txt", "camera_calibration.txt"})
    EXPECT_TRUE(std::filesystem::exists(dir / p)) << p;
  const cv::Mat depth = cv::imread((dir / "Images_Depth/seq1_000000.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(depth.type(), CV_16UC1);
  EXPECT_EQ(depth.size(), cv::Size(960, 540));
  EXPECT_EQ(truth.images.size(), 7u);
}

TEST(AnnotationsSynth, MaHasOldPedestrianNamesUnknownDepthsAndEmptyFrames) {
  ScratchDir dir("ann-synth");
  const auto o = options(dir, 10, false);
  synth::synth_ma(o);
  std::string all;
  for (const auto& e : std::filesystem::directory_iterator(dir / "Annotations_RGB")) all += timclr::read_file(e.path());
  EXPECT_NE(all.find("name: pedestrian"), std::string::npos);
  EXPECT_NE(all.find("name: walking_frame"), std::string::npos);
  EXPECT_NE(all.find("depth: -1\n"), std::string::npos);
  EXPECT_EQ(timclr::read_file(dir / "Annotations_RGB/seq3_000004.yml").find("object"), std::string::npos);
}

TEST(AnnotationsSynth, IodQhdFilesCarryFullHdCoordinates) {
  ScratchDir dir("ann-synth");
  const auto o = options(dir, 2);
  const an::Dataset truth = synth::synth_iod(o);
  ASSERT_FALSE(truth.annotations.empty());
  const auto& box = truth.annotations[0];
  const an::FrameAnnotation file = an::read_opencv_annotation(dir / "Annotations/frame_000000.yml", "f");
  EXPECT_EQ(file.width, 1920);
  ASSERT_FALSE(file.objects.empty());
  EXPECT_EQ(file.objects[0].xmin, 2 * box.x);
  EXPECT_EQ(file.objects[0].ymax, 2 * (box.y + box.h));
  EXPECT_EQ(cv::imread((dir / "ImagesQhd/frame_000000.png").string()).size(), cv::Size(960, 540));
}

TEST(AnnotationsSynth, SameSeedSameFiles) {
  ScratchDir a("ann-synth"), b("ann-synth");
  synth::DetectionSynthOptions o;
  o.images = 3;
  o.out = a.path();
  synth::synth_voc(o);
  o.out = b.path();
  synth::synth_voc(o);
  EXPECT_EQ(timclr::file_digest(a / "JPEGImages/usar_s0_0000.png"),
            timclr::file_digest(b / "JPEGImages/usar_s0_0000.png"));
  EXPECT_EQ(timclr::read_file(a / "Annotations/usar_s2_0001.xml"),
            timclr::read_file(b / "Annotations/usar_s2_0001.xml"));
}
