#pragma once
// Shared pieces of the fixture generators (not part of the public API).
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "libdata/annotations/dataset.hpp"
#include "libdata/annotations/figure.hpp"

namespace timclr::synth::detection_detail {

using annotations::Annotation;
using annotations::Dataset;
using annotations::Scene;
namespace fs = std::filesystem;

// Writes a small fixture file through a temporary name and a rename, without the fsync of
// write_file_atomic: fixtures are regenerated at will, and tens of thousands of fsyncs (the
// benchmark's fixture) would take minutes.
void write_text(const fs::path& path, const std::string& contents);

// Encodes and writes a PNG atomically (8-bit BGR or 16-bit grey).
void write_png(const fs::path& path, const cv::Mat& image);

// One list file per entry: ImageSets/<name>.txt with one frame stem per line.
void write_image_sets(const fs::path& dir, const std::map<std::string, std::vector<std::string>>& lists);

// The COCO fixture files (USAR-like and people): an image record with timclr's `depth_file`
// (the depth PNG of the same name), a box record (area w h, iscrowd 0), and the whole file,
// written atomically.
nlohmann::json coco_image(int id, const std::string& file_name, int width, int height);
nlohmann::json coco_annotation(const Annotation& a);
void write_coco(const fs::path& file, const std::string& description, const nlohmann::json& images,
                const nlohmann::json& annotations, const nlohmann::json& categories);

// The USAR-like plan shared by the VOC / YOLO / COCO generators: frame stems, groups, test sets.
struct UsarFrame {
  std::string stem, group, testset;  // testset empty for training frames
  int figures = 0;
};
std::vector<UsarFrame> plan_usar(int images);
constexpr int kUsarWidth = 640, kUsarHeight = 480;
const std::vector<std::string>& usar_classes();  // arm foot hand head leg torso (ids 1..6)
// The truth record a USAR-like generator starts from: named `format`, rooted at `root`, with
// the usar_classes() as categories 1..6.
Dataset usar_truth(const std::string& format, const fs::path& root);

// Renders a USAR frame and adds its image and body-part boxes to `truth`; writes RGB and depth
// when `write`. Returns the new image's id.
int add_usar_frame(Dataset& truth, const UsarFrame& frame, const std::string& rgb, const std::string& depth,
                   SplitMix64& rng, bool write, const std::string& source_file, Scene* scene_out = nullptr);

// The ImageSets of a USAR plan (TS1, TS2, TS3).
std::map<std::string, std::vector<std::string>> usar_lists(const std::vector<UsarFrame>& plan);

}  // namespace timclr::synth::detection_detail
