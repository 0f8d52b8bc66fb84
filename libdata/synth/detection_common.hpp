#pragma once
// Shared pieces of the fixture generators (not part of the public API).
#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "libdata/annotations/dataset.hpp"
#include "libdata/annotations/figure.hpp"

namespace timclr::annotations::synth_detail {

// Writes a small fixture file through a temporary name and a rename, without the fsync of
// write_file_atomic: fixtures are regenerated at will, and tens of thousands of fsyncs (the
// benchmark's fixture) would take minutes.
void write_text(const fs::path& path, const std::string& contents);

// Encodes and writes a PNG atomically (8-bit BGR or 16-bit grey).
void write_png(const fs::path& path, const cv::Mat& image);

// One list file per entry: ImageSets/<name>.txt with one frame stem per line.
void write_image_sets(const fs::path& dir, const std::map<std::string, std::vector<std::string>>& lists);

// The USAR-like plan shared by the VOC / YOLO / COCO generators: frame stems, groups, test sets.
struct UsarFrame {
  std::string stem, group, testset;  // testset empty for training frames
  int figures = 0;
};
std::vector<UsarFrame> plan_usar(int images);
constexpr int kUsarWidth = 640, kUsarHeight = 480;
const std::vector<std::string>& usar_classes();  // arm foot hand head leg torso (ids 1..6)

// Renders a USAR frame and adds its image and body-part boxes to `truth`; writes RGB and depth
// when `write`. Returns the new image's id.
int add_usar_frame(Dataset& truth, const UsarFrame& frame, const std::string& rgb, const std::string& depth,
                   SplitMix64& rng, bool write, const std::string& source_file, Scene* scene_out = nullptr);

// The ImageSets of a USAR plan (TS1, TS2, TS3).
std::map<std::string, std::vector<std::string>> usar_lists(const std::vector<UsarFrame>& plan);

}  // namespace timclr::annotations::synth_detail
