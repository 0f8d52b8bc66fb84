#pragma once
// Person-like figures for fixtures: a filled head circle, torso and limbs drawn into an RGB image
// and a 16-bit depth image, with the exact boxes of the whole figure and of each body part.
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "libdata/core/random.hpp"

namespace timclr::annotations {

struct BodyPart {
  std::string name;  // one of arm foot hand head leg torso
  cv::Rect box;
};

struct Figure {
  cv::Rect box;       // the whole figure; every drawn pixel lies inside, and it touches all four edges
  int depth_mm = 0;   // distance of the figure's plane
  cv::Scalar colour;  // BGR fill
  std::vector<BodyPart> parts;
};

struct Scene {
  cv::Mat rgb;    // CV_8UC3, OpenCV's BGR order (what cv::imwrite expects)
  cv::Mat depth;  // CV_16UC1, millimetres, 0 = no reading
  std::vector<Figure> figures;
};

// The ten part boxes (2 arms, 2 hands, 2 legs, 2 feet, head, torso) of a figure filling `box`.
std::vector<BodyPart> body_parts(const cv::Rect& box);

// Places `count` non-overlapping figures (boxes, depths, colours) without drawing them: what
// render_scene draws for the same generator state. Fixtures without images use it alone.
std::vector<Figure> layout_figures(cv::Size size, int count, SplitMix64& rng);

// Renders `count` non-overlapping figures (0 allowed) on a wall-and-floor background. `dim`
// darkens the RGB image (the low-light test set). Deterministic in `rng`.
Scene render_scene(cv::Size size, int count, SplitMix64& rng, bool dim = false);

// 8-bit jet colour map of a depth image (near = red), 0 readings black, like MA's DepthJet.
cv::Mat depth_jet(const cv::Mat& depth_mm);

}  // namespace timclr::annotations
