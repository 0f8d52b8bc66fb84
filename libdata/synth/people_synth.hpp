#pragma once
// The hard synthetic RGB-D people set (`timclr synth people`): articulated figures of `synth ntu`
// in its rooms, made hard on purpose (occlusion, light, pose, borders, mobility aids, person-like
// distractors, depth defects), with every factor recorded per image and per box.
//
// Boxes are the visible extent of each person (with the aid they use) in the rendered instance
// mask. A person is labelled when its visible pixels number at least `min_visible_px` AND are at
// least `min_visible_fraction` of its whole unoccluded, untruncated silhouette; people below the
// threshold (fully hidden ones included) are not labelled but stay in the mask.
//
// Written beside the dataset in the chosen release format: Masks/<stem>.png (16-bit instance ids:
// people 1.., furniture 1000.., distractors 2000..) and timclr_factors.json (every image's and
// box's factors, which `labels import` attaches to the unified record).
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "libdata/annotations/dataset.hpp"
#include "libdata/core/progress_sink.hpp"

namespace timclr::synth {

using Range = std::pair<double, double>;

struct PeopleSynthOptions {
  std::filesystem::path out;
  int images = 100;
  std::uint64_t seed = 0;
  std::string format = "ma";  // ma iod voc yolo coco
  int width = 960, height = 540;
  int threads = 0;                   // 0 = TBB default
  ProgressSink* progress = nullptr;  // null: silent
  bool write_masks = true;
  Range people{1, 4};  // people per image (uniform integer)
  // Rates are probabilities: per person for furniture occlusion, truncation and aids, per image
  // for the rest. The three light conditions exclude each other (their rates sum to <= 1).
  double furniture_occlusion = 0.3, people_occlusion = 0.25, truncation = 0.15, aids = 0.3;
  double low_light = 0.15, over_exposure = 0.1, colour_cast = 0.1;
  Range low_light_gain{0.08, 0.3}, low_light_noise{4, 12}, over_exposure_gain{1.8, 3.0}, cast_strength{0.25, 0.5};
  std::vector<double> pose_weights{2, 2, 1, 1, 1, 0.5};  // standing walking sitting bending crouching lying
  double mannequins = 0.2, posters = 0.2;
  double depth_holes = 0.3, flying_pixels = 0.5, range_limit = 0.3, quantisation = 1.0;
  double min_visible_fraction = 0.15;
  int min_visible_px = 64;
};

// Per-format layout names (RGB, depth and depth-jet folders) of the writers.
const std::vector<std::string>& people_formats();

// Generates the set; returns the ground truth as `labels import` of the written tree gives it
// (factors attached). Same options, same bytes, for any thread count. DataError on bad options.
annotations::Dataset generate_people(const PeopleSynthOptions& options);

// "A-B" or "A" -> range; DataError naming `flag` otherwise.
Range parse_range(const std::string& text, const std::string& flag);
// "standing=2,lying=0.5,..." -> weights in pose_names() order (unnamed poses keep `base`).
std::vector<double> parse_pose_weights(const std::string& text, std::vector<double> base);

}  // namespace timclr::synth
