// RGB <-> depth registration: the fit recovers the generator's known map; the warp puts depth on the figure.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/depth/depth_frame.hpp"
#include "libdata/ntu/indexer.hpp"
#include "libdata/ntu/skeleton.hpp"
#include "libdata/registration/depth_to_color.hpp"
#include "libdata/rgbd/rgbd_frames.hpp"
#include "support/ntu_fixture.hpp"
#include "support/test_support.hpp"

namespace fs = std::filesystem;
using namespace timclr;

namespace {

cv::Matx23d truth_map(const fs::path& root, const std::string& key) {
  const auto m = read_json(root / "synth_truth.json")["depth_to_color"][key];
  cv::Matx23d a;
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c) a(r, c) = m[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)];
  return a;
}

ntu::Catalog catalog_of(const fs::path& root) {
  ntu::IndexOptions o;
  o.root = root;
  return ntu::index_catalog(o);
}

}  // namespace

TEST(Registration, FitReproducesTheKnownMapToUnderOnePixel) {
  const fs::path root = test::ntu_fixture(test::small_ntu_options());
  const auto table = registration::fit_registration(catalog_of(root));
  ASSERT_FALSE(table.maps.empty());
  for (const auto& [key, m] : table.maps) {
    registration::DepthToColorMap truth;
    truth.affine = truth_map(root, key);
    std::vector<double> errors;
    for (int y = 0; y < 424; y += 16)
      for (int x = 0; x < 512; x += 16) {
        const cv::Point2d a = m.apply({double(x), double(y)}), b = truth.apply({double(x), double(y)});
        errors.push_back(std::hypot(a.x - b.x, a.y - b.y));
      }
    std::sort(errors.begin(), errors.end());
    EXPECT_LT(errors[errors.size() / 2], 1.0) << key;  // over the whole depth image, not just where joints were
    EXPECT_EQ(m.source, "fitted");
    EXPECT_LT(m.median_residual, 1.0) << key;      // sensor jitter of 0.5 px
    EXPECT_GT(m.p95_residual, m.median_residual);  // the planted outliers are reported, not hidden
    EXPECT_LT(m.inliers, m.joints_used);           // RANSAC rejected the outliers
  }
}

TEST(Registration, SetupWithoutSkeletonsFallsBackToTheDocumentedDefault) {
  const fs::path root = test::ntu_fixture(test::small_ntu_options());
  const auto catalog = catalog_of(root);
  const auto table = registration::fit_registration(catalog);
  for (const auto& e : catalog.samples)
    if (e.has_defect(ntu::defect::kMissingSkeleton) && !table.maps.count(e.id.setup_camera())) {
      const auto& m = table.for_sample(e.id);
      EXPECT_EQ(m.source, "default");
      EXPECT_NEAR(m.affine(0, 0), 2.9, 1e-12);
      return;
    }
  GTEST_SKIP() << "the sample without skeleton shares its setup+camera with another sample";
}

TEST(Registration, TableRoundTripsThroughJson) {
  const auto table = registration::fit_registration(catalog_of(test::ntu_fixture(test::small_ntu_options())));
  test::ScratchDir scratch("registration-json");
  table.save(scratch / "r.json");
  const auto back = registration::RegistrationTable::load(scratch / "r.json");
  EXPECT_EQ(back.to_json(), table.to_json());
  EXPECT_EQ(back.digest(), table.digest());
}

TEST(Registration, WarpIsNearestNeighbourAndKeepsZeroAsNoReading) {
  cv::Mat depth(424, 512, CV_16UC1, cv::Scalar(0));
  depth(cv::Rect(100, 100, 50, 50)).setTo(1000);
  depth(cv::Rect(150, 100, 50, 50)).setTo(3000);  // a depth edge
  const auto out = registration::register_depth(depth, registration::default_map(), {456, 256});
  ASSERT_EQ(out.type(), CV_16UC1);
  ASSERT_EQ(out.size(), cv::Size(456, 256));
  for (int y = 0; y < out.rows; ++y)
    for (int x = 0; x < out.cols; ++x) {
      const auto v = out.at<std::uint16_t>(y, x);
      EXPECT_TRUE(v == 0 || v == 1000 || v == 3000) << v;  // never a blend across the edge
    }
  EXPECT_GT(cv::countNonZero(out == 1000), 100);
}

TEST(Registration, RegisteredDepthLandsOnTheFigure) {
  const fs::path root = test::ntu_fixture(test::small_ntu_options());
  const auto catalog = catalog_of(root);
  const auto table = registration::fit_registration(catalog);
  const std::string id = read_json(root / "synth_truth.json")["samples"][0]["id"];
  const auto& entry = *catalog.find(id);
  const cv::Size size = rgbd::working_size(256);
  const auto frames = rgbd::load_rgbd_frames(catalog, entry, {5, 40}, size, table.for_sample(entry.id));
  const auto skeleton = ntu::read_skeleton(catalog.resolve(entry.skeleton));
  int on_figure = 0, tested = 0;
  for (const auto& f : frames) {
    for (int joint : {0, 1, 20}) {  // spine base, mid, shoulder: inside the torso
      const auto& j =
          skeleton.frames[static_cast<std::size_t>(f.index)].bodies[0].joints[static_cast<std::size_t>(joint)];
      const int x = cvRound((j.color_x + 0.5) * size.width / 1920.0 - 0.5);
      const int y = cvRound((j.color_y + 0.5) * size.height / 1080.0 - 0.5);
      ++tested;
      const auto d = f.depth.at<std::uint16_t>(y, x);
      on_figure += d > 0 && std::abs(d - 1000.0 * j.z) < 250;
    }
  }
  EXPECT_EQ(on_figure, tested);
}

TEST(RgbdFrames, WorkingSizeKeepsAspectAndIsEven) {
  EXPECT_EQ(rgbd::working_size(256), cv::Size(456, 256));
  EXPECT_EQ(rgbd::working_size(1080), cv::Size(1920, 1080));
  EXPECT_EQ(rgbd::working_size(90), cv::Size(160, 90));
}

TEST(RgbdFrames, LoadsTheAskedFramesAtTheWorkingSize) {
  const fs::path root = test::ntu_fixture(test::small_ntu_options());
  const auto catalog = catalog_of(root);
  const auto& entry = catalog.samples.front();
  const auto frames = rgbd::load_rgbd_frames(catalog, entry, {0, 1, 50}, {80, 46}, registration::default_map());
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[2].index, 50);
  for (const auto& f : frames) {
    EXPECT_EQ(f.rgb.type(), CV_8UC3);
    EXPECT_EQ(f.rgb.size(), cv::Size(80, 46));
    EXPECT_EQ(f.depth.type(), CV_16UC1);
    EXPECT_EQ(f.depth.size(), cv::Size(80, 46));
  }
  EXPECT_GT(cv::norm(frames[0].rgb, frames[2].rgb, cv::NORM_L1), 0.0);  // the scene moves
}

TEST(RgbdFrames, IndicesOutsideTheUsableRangeAreRejectedWithTheSample) {
  const fs::path root = test::ntu_fixture(test::small_ntu_options());
  const auto catalog = catalog_of(root);
  const auto& entry = catalog.samples.front();
  try {
    rgbd::load_rgbd_frames(catalog, entry, {3, 60}, {80, 46}, registration::default_map());
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find(entry.id.str()), std::string::npos) << e.what();
  }
  EXPECT_THROW(rgbd::load_rgbd_frames(catalog, entry, {5, 5}, {80, 46}, registration::default_map()), DataError);
}

TEST(DepthFrame, EightBitOrWrongSizeOrMissingIsAClearError) {
  test::ScratchDir scratch("depth-bad");
  cv::imwrite((scratch / "jet.png").string(), cv::Mat(424, 512, CV_8UC3, cv::Scalar(1, 2, 3)));
  cv::imwrite((scratch / "small.png").string(), cv::Mat(10, 10, CV_16UC1, cv::Scalar(5)));
  for (const char* name : {"jet.png", "small.png", "missing.png"}) {
    try {
      depth::read_depth_frame(scratch / name, "S001C001P001R001A001", 7);
      FAIL() << name;
    } catch (const DataError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(name), std::string::npos) << msg;
      EXPECT_NE(msg.find("frame 7"), std::string::npos) << msg;
      EXPECT_NE(msg.find("S001C001P001R001A001"), std::string::npos) << msg;
    }
  }
}

TEST(Registration, WarpSamplesTheDepthPixelUnderEachRgbPixelCentre) {
  // RGB pixel (x, y) at working scale s covers full-HD point ((x + 0.5) / s - 0.5, ...), whose
  // depth pixel under the map is the one sampled (nearest).
  cv::Mat depth(424, 512, CV_16UC1);
  cv::RNG(3).fill(depth, cv::RNG::UNIFORM, 1, 60000);
  const auto map = registration::default_map();
  const cv::Size size(456, 256);
  const cv::Mat out = registration::register_depth(depth, map, size);
  cv::Matx33d a(map.affine(0, 0), map.affine(0, 1), map.affine(0, 2), map.affine(1, 0), map.affine(1, 1),
                map.affine(1, 2), 0, 0, 1);
  const cv::Matx33d inv = a.inv();
  const double sx = size.width / 1920.0, sy = size.height / 1080.0;
  int compared = 0, equal = 0;
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      const cv::Vec3d hd((x + 0.5) / sx - 0.5, (y + 0.5) / sy - 0.5, 1.0);
      const cv::Vec3d d = inv * hd;
      const int dx = cvRound(d[0]), dy = cvRound(d[1]);
      if (dx < 1 || dy < 1 || dx > 510 || dy > 422) continue;
      ++compared;
      equal += out.at<std::uint16_t>(y, x) == depth.at<std::uint16_t>(dy, dx);
    }
  ASSERT_GT(compared, 50000);
  EXPECT_GT(equal, compared * 99 / 100);  // ties at exactly half a pixel may round either way
}
