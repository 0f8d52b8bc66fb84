// Detection shards: letterbox geometry, HDF5 layout, depth kept exact, manifest digests.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "libdata/annotations/contact_sheet.hpp"
#include "libdata/annotations/formats/importer.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/depth/depth_colour.hpp"
#include "libdata/shards/detection_shard_reader.hpp"
#include "libdata/shards/detection_shard_writer.hpp"
#include "libdata/shards/h5.hpp"
#include "libdata/synth/detection_synth.hpp"
#include "support/annotation_fixture.hpp"
#include "support/test_support.hpp"

namespace an = timclr::annotations;
namespace h5 = timclr::shards::h5;
using timclr::test::imported_ma;
using timclr::test::ScratchDir;

TEST(AnnotationsShards, LayoutBoxesAndManifest) {
  ScratchDir dir("ann-shards");
  const an::Dataset d = imported_ma(dir, 5);
  const auto s = timclr::test::write_shards(d, dir / "out", 128, 3);
  EXPECT_EQ(s.shards, 2u);
  EXPECT_EQ(s.images, 5u);
  EXPECT_EQ(s.boxes, d.annotations.size());
  const auto manifest = timclr::read_json(dir / "out/manifest.json");
  ASSERT_EQ(manifest["shards"].size(), 2u);
  EXPECT_EQ(manifest["shards"][0]["digest"], timclr::file_digest(dir / "out/det-00000.h5"));
  const h5::Handle f = h5::open_file(dir / "out/det-00000.h5");
  EXPECT_EQ(h5::dims(h5::open_dataset(f, "rgb")), (std::vector<hsize_t>{3, 128, 128, 3}));
  EXPECT_EQ(h5::dims(h5::open_dataset(f, "depth")), (std::vector<hsize_t>{3, 128, 128}));
  // The first box maps back to its source pixels through the stored letterbox.
  std::vector<double> lb(9);
  h5::read_rows(h5::open_dataset(f, "letterbox"), H5T_NATIVE_DOUBLE, 0, 3, lb.data());
  std::vector<float> box(4);
  h5::read_rows(h5::open_dataset(f, "boxes"), H5T_NATIVE_FLOAT, 0, 1, box.data());
  const auto& a = d.annotations[0];
  EXPECT_NEAR((box[0] - lb[1]) / lb[0], a.x, 1e-3);
  EXPECT_NEAR((box[1] - lb[2]) / lb[0], a.y, 1e-3);
  EXPECT_NEAR(box[3] / lb[0], a.h, 1e-3);
}

TEST(AnnotationsShards, DepthIsResampledNearestNeighbour) {
  ScratchDir dir("ann-shards");
  const an::Dataset d = imported_ma(dir, 1);
  timclr::shards::DetectionShardOptions o;
  o.size = 96;
  timclr::shards::write_detection_shards(d, dir / "out", o);
  const h5::Handle f = h5::open_file(dir / "out/det-00000.h5");
  std::vector<std::uint16_t> depth(96 * 96);
  h5::read_rows(h5::open_dataset(f, "depth"), H5T_NATIVE_UINT16, 0, 1, depth.data());
  const cv::Mat source = cv::imread((d.root / d.images[0].depth).string(), cv::IMREAD_UNCHANGED);
  std::set<std::uint16_t> allowed(source.begin<std::uint16_t>(), source.end<std::uint16_t>());
  allowed.insert(0);
  for (auto v : depth) ASSERT_TRUE(allowed.count(v)) << v << " is not a source depth value";
}

// A depth image of another size than its RGB is resized onto the RGB grid, and the summary counts
// it with the first one's sizes and factor (the job's note); same-size depth is not counted.
TEST(AnnotationsShards, ResizedDepthIsCountedWithItsFactor) {
  ScratchDir dir("ann-shards-resized");
  const an::Dataset d = imported_ma(dir, 2);
  timclr::shards::DetectionShardOptions o;
  o.size = 64;
  EXPECT_EQ(timclr::shards::write_detection_shards(d, dir / "out", o).depth_resized, 0u);
  const auto depth_file = d.root / d.images[1].depth;
  const cv::Mat full = cv::imread(depth_file.string(), cv::IMREAD_UNCHANGED);
  cv::Mat half;
  cv::resize(full, half, {full.cols / 2, full.rows / 2}, 0, 0, cv::INTER_NEAREST);
  ASSERT_TRUE(cv::imwrite(depth_file.string(), half));
  const auto s = timclr::shards::write_detection_shards(d, dir / "out", o);
  EXPECT_EQ(s.depth_resized, 1u);
  EXPECT_EQ(s.depth_resized_example, d.images[1].depth + ": " + std::to_string(half.cols) + "x" +
                                         std::to_string(half.rows) + " -> " + std::to_string(full.cols) + "x" +
                                         std::to_string(full.rows) + " (x2)");
  EXPECT_EQ(s.images, 2u);
}

// labels draw's sheet colours depth as shards preview does (one scale, depth_colour.hpp) and ends
// with the legend: a pixel of 4 m is the scale's colour for 4 m in both, and the legend's bar is
// drawn under the tiles.
TEST(AnnotationsShards, TheContactSheetSharesThePreviewsDepthScaleAndHasALegend) {
  ScratchDir dir("ann-sheet");
  an::Dataset d = imported_ma(dir, 1);
  const auto depth_file = d.root / d.images[0].depth;
  cv::Mat depth(d.images[0].height, d.images[0].width, CV_16UC1, cv::Scalar(4000));
  depth(cv::Rect(0, 0, depth.cols / 4, depth.rows / 4)).setTo(0);
  ASSERT_TRUE(cv::imwrite(depth_file.string(), depth));
  d.annotations.clear();
  const int tile = 160;
  const cv::Mat sheet = an::contact_sheet(d, 1, tile);
  const int tile_h = cvRound(d.images[0].height * static_cast<double>(tile) / d.images[0].width);
  ASSERT_EQ(sheet.rows, tile_h + 24);
  const cv::Mat four_m = timclr::depth::colorize_depth(cv::Mat(1, 1, CV_16UC1, cv::Scalar(4000)));
  EXPECT_EQ(sheet.at<cv::Vec3b>(tile_h - 2, 2 * tile - 2), four_m.at<cv::Vec3b>(0, 0));
  EXPECT_EQ(sheet.at<cv::Vec3b>(2, tile + 2), cv::Vec3b(0, 0, 0));  // no reading: black
  // The legend's bar starts 100 px in: its first colour is the scale's near end.
  const cv::Mat near = timclr::depth::colorize_depth(cv::Mat(1, 1, CV_16UC1, cv::Scalar(500)));
  EXPECT_EQ(sheet.at<cv::Vec3b>(tile_h + 1 + 10, 6 + 100), near.at<cv::Vec3b>(0, 0));
}

TEST(AnnotationsShards, MissingImageIsSkippedAndRecorded) {
  ScratchDir dir("ann-shards");
  const an::Dataset d = imported_ma(dir, 3);
  std::filesystem::remove(d.root / d.images[1].rgb);
  timclr::shards::DetectionShardOptions o;
  o.size = 64;
  const auto s = timclr::shards::write_detection_shards(d, dir / "out", o);
  EXPECT_EQ(s.images, 2u);
  ASSERT_EQ(s.skipped.size(), 1u);
  EXPECT_NE(s.skipped[0].reason.find(d.images[1].rgb), std::string::npos);
  EXPECT_EQ(timclr::read_json(dir / "out/manifest.json")["skipped"].size(), 1u);
}

// A label budget (labels shards --images N --order-seed S) keeps the first N images of one order:
// a smaller budget's images are among a larger one's, another seed draws another order, the
// manifest records the budget, and a budget above the selection is refused naming both counts.
TEST(AnnotationsShards, LabelBudgetsNestAndAreRecorded) {
  ScratchDir dir("ann-shards-budget");
  const an::Dataset d = imported_ma(dir, 8);
  const auto ids = [&](std::size_t images, std::uint64_t seed, const std::string& name) {
    timclr::shards::DetectionShardOptions o;
    o.size = 64;
    o.images = images;
    o.order_seed = seed;
    timclr::shards::write_detection_shards(d, dir / name, o);
    const timclr::shards::DetectionShardReader reader(dir / name);
    std::set<int> out;
    for (std::size_t i = 0; i < reader.size(); ++i) out.insert(reader.read_labels(i).image_id);
    return out;
  };
  const auto two = ids(2, 0, "b2"), five = ids(5, 0, "b5"), all = ids(8, 0, "b8");
  EXPECT_EQ(two.size(), 2u);
  EXPECT_EQ(five.size(), 5u);
  EXPECT_EQ(all.size(), 8u);
  for (int id : two) EXPECT_TRUE(five.count(id)) << id;
  EXPECT_EQ(ids(5, 0, "b5again"), five);  // the same on every run
  bool differs = false;
  for (std::uint64_t seed = 1; seed < 6 && !differs; ++seed)
    differs = ids(5, seed, "b5s" + std::to_string(seed)) != five;
  EXPECT_TRUE(differs) << "five seeds drew the same 5 of 8 images";
  const auto manifest = timclr::read_json(dir / "b2/manifest.json");
  EXPECT_EQ(manifest["budget"]["images"], 2);
  EXPECT_EQ(manifest["budget"]["order_seed"], 0);
  timclr::shards::DetectionShardOptions o;
  o.images = 9;
  try {
    timclr::shards::write_detection_shards(d, dir / "b9", o);
    ADD_FAILURE() << "a budget of 9 from 8 images was written";
  } catch (const timclr::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("--images 9: the selection has 8 images"), std::string::npos) << e.what();
  }
}
