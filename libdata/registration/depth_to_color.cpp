#include "libdata/registration/depth_to_color.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/json_fields.hpp"

namespace timclr::registration {

cv::Point2d DepthToColorMap::apply(const cv::Point2d& d) const {
  return {affine(0, 0) * d.x + affine(0, 1) * d.y + affine(0, 2),
          affine(1, 0) * d.x + affine(1, 1) * d.y + affine(1, 2)};
}

nlohmann::json DepthToColorMap::to_json() const {
  return {{"affine", {{affine(0, 0), affine(0, 1), affine(0, 2)}, {affine(1, 0), affine(1, 1), affine(1, 2)}}},
          {"source", source},
          {"joints_used", joints_used},
          {"inliers", inliers},
          {"median_residual_px", median_residual},
          {"p95_residual_px", p95_residual}};
}

DepthToColorMap DepthToColorMap::from_json(const nlohmann::json& j) {
  DepthToColorMap m;
  const auto& a = j.at("affine");
  if (!a.is_array() || a.size() != 2 || a[0].size() != 3 || a[1].size() != 3)
    fail("registration: 'affine' must be a 2x3 array");
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c)
      m.affine(r, c) = a[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)].get<double>();
  m.source = j.value("source", "fitted");
  m.joints_used = j.value("joints_used", 0L);
  m.inliers = j.value("inliers", 0L);
  m.median_residual = j.value("median_residual_px", -1.0);
  m.p95_residual = j.value("p95_residual_px", -1.0);
  return m;
}

DepthToColorMap default_map() {
  DepthToColorMap m;
  m.affine = cv::Matx23d(2.9, 0, 960 - 2.9 * 256, 0, 2.9, 540 - 2.9 * 212);
  m.source = "default";
  return m;
}

const DepthToColorMap& RegistrationTable::for_sample(const ntu::SampleId& id) const {
  static const DepthToColorMap fallback = default_map();
  const auto it = maps.find(id.setup_camera());
  return it == maps.end() ? fallback : it->second;
}

nlohmann::json RegistrationTable::to_json() const {
  nlohmann::json j = {{"format", "timclr-registration"}, {"version", 1}, {"default", default_map().to_json()}};
  j["maps"] = nlohmann::json::object();
  for (const auto& [key, m] : maps) j["maps"][key] = m.to_json();
  return j;
}

RegistrationTable RegistrationTable::from_json(const nlohmann::json& j) {
  if (!tag_is(j, "format", "timclr-registration")) fail("registration file: 'format' is not \"timclr-registration\"");
  RegistrationTable t;
  try {
    for (const auto& [key, value] : j.at("maps").items()) t.maps[key] = DepthToColorMap::from_json(value);
  } catch (const nlohmann::json::exception& e) {
    fail(std::string("registration file: ") + e.what());
  }
  return t;
}

RegistrationTable RegistrationTable::load(const std::filesystem::path& path) {
  try {
    return from_json(read_json(path));
  } catch (const DataError& e) {
    fail(Where(path.string()), e.what());
  }
}

void RegistrationTable::save(const std::filesystem::path& path) const { write_json_atomic(path, to_json()); }

std::string RegistrationTable::digest() const { return bytes_digest(to_json().dump()); }

DepthToColorMap fit_depth_to_color(const std::vector<cv::Point2f>& depth, const std::vector<cv::Point2f>& color,
                                   double threshold) {
  if (depth.size() != color.size()) fail("fit_depth_to_color: point lists differ in length");
  if (depth.size() < 3) return default_map();
  std::vector<uchar> inlier_mask;
  cv::Mat a = cv::estimateAffine2D(depth, color, inlier_mask, cv::RANSAC, threshold, 2000, 0.999, 20);
  if (a.empty()) return default_map();
  DepthToColorMap m;
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c) m.affine(r, c) = a.at<double>(r, c);
  m.source = "fitted";
  m.joints_used = static_cast<long>(depth.size());
  m.inliers = std::count(inlier_mask.begin(), inlier_mask.end(), uchar{1});
  std::vector<double> residuals(depth.size());
  for (std::size_t i = 0; i < depth.size(); ++i) {
    const cv::Point2d p = m.apply(depth[i]);
    residuals[i] = std::hypot(p.x - color[i].x, p.y - color[i].y);
  }
  auto quantile = [&](double q) {
    const std::size_t k = std::min(
        residuals.size() - 1, static_cast<std::size_t>(std::lround(q * static_cast<double>(residuals.size() - 1))));
    std::nth_element(residuals.begin(), residuals.begin() + static_cast<long>(k), residuals.end());
    return residuals[k];
  };
  m.median_residual = quantile(0.5);
  m.p95_residual = quantile(0.95);
  return m;
}

cv::Mat register_depth(const cv::Mat& depth, const DepthToColorMap& map, cv::Size rgb_size, cv::Size colour_size) {
  const double sx = static_cast<double>(rgb_size.width) / colour_size.width;
  const double sy = static_cast<double>(rgb_size.height) / colour_size.height;
  const cv::Matx23d& a = map.affine;
  // Scaling aligns pixel centres (as sws_scale and cv::resize do): x_rgb = (x_hd + 0.5) sx - 0.5.
  const cv::Matx23d to_rgb(sx * a(0, 0), sx * a(0, 1), sx * a(0, 2) + 0.5 * sx - 0.5, sy * a(1, 0), sy * a(1, 1),
                           sy * a(1, 2) + 0.5 * sy - 0.5);
  cv::Mat out;
  cv::warpAffine(depth, out, to_rgb, rgb_size, cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(0));
  return out;
}

}  // namespace timclr::registration
