#pragma once
// RGB <-> depth registration for NTU RGB+D. No calibration was released, so each setup+camera
// pair ("S001C002") gets an affine map from depth pixels (512x424) to full-HD colour pixels
// (1920x1080), fitted from the skeleton joints that carry both coordinates.
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "libdata/core/progress_sink.hpp"
#include "libdata/ntu/catalog.hpp"

namespace timclr::registration {

inline const cv::Size kFullHd{1920, 1080};

struct DepthToColorMap {
  // colour = affine * [depthX, depthY, 1]^T, colour in full-HD pixels.
  cv::Matx23d affine = cv::Matx23d::eye();
  std::string source = "default";  // "fitted" or "default"
  long joints_used = 0;            // joint pairs that entered the fit
  long inliers = 0;                // RANSAC inliers among them
  double median_residual = -1;     // colour pixels, over all joints used (-1 when not fitted)
  double p95_residual = -1;

  cv::Point2d apply(const cv::Point2d& depth_px) const;
  nlohmann::json to_json() const;
  static DepthToColorMap from_json(const nlohmann::json& j);
};

// The documented fallback for setups without usable skeletons: the nominal Kinect v2 geometry
// (colour fx ~1060 px over depth fx ~365 px gives scale 2.9; both principal points centred):
//   colorX = 2.9 depthX + 217.6,  colorY = 2.9 depthY - 74.8.
DepthToColorMap default_map();

class RegistrationTable {
 public:
  std::map<std::string, DepthToColorMap> maps;  // by "SsssCccc"

  // The fitted map of the sample's setup+camera, else default_map().
  const DepthToColorMap& for_sample(const ntu::SampleId& id) const;
  nlohmann::json to_json() const;
  static RegistrationTable from_json(const nlohmann::json& j);  // DataError on malformed input
  static RegistrationTable load(const std::filesystem::path& path);
  void save(const std::filesystem::path& path) const;  // atomic
  // A table with no fitted map: every sample uses default_map().
  static RegistrationTable defaults() { return {}; }
  // Content digest (xxh128 of the canonical JSON), recorded by shards that used this table.
  std::string digest() const;
};

// Robust fit (RANSAC affine, `threshold` colour pixels, then refined on the inliers) of
// depth -> colour from matched points. Fewer than 3 points gives default_map().
DepthToColorMap fit_depth_to_color(const std::vector<cv::Point2f>& depth, const std::vector<cv::Point2f>& color,
                                   double threshold = 3.0);

struct FitOptions {
  double ransac_threshold = 3.0;           // colour pixels
  std::size_t max_joints_per_key = 20000;  // deterministic subsample above this
  int threads = 0;
  ProgressSink* progress = nullptr;  // null: silent
};

// Reads the skeletons of every catalog sample (tracked joints only; empty/NaN frames and
// off-image coordinates dropped) and fits one map per setup+camera. Unreadable skeletons are
// skipped (they are already catalog defects).
RegistrationTable fit_registration(const ntu::Catalog& catalog, const FitOptions& options = {});

// Warps a depth frame onto an RGB grid of `rgb_size` (a scaled full-HD frame): nearest
// neighbour only, so no value is interpolated across a depth edge, and 0 stays "no reading".
// `colour_size` is the size of the colour frame the map targets (full HD for NTU's maps; another
// source's own RGB size for a sequence's registration).
cv::Mat register_depth(const cv::Mat& depth, const DepthToColorMap& map, cv::Size rgb_size,
                       cv::Size colour_size = kFullHd);

}  // namespace timclr::registration
