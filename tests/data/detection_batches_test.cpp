// Detection shards reader and augmented detection batches: boxes stay on their pixels through
// every geometric step, depth is never interpolated, padding stays padding, batches depend only
// on (seed, epoch, image), and bad shards are errors naming the file.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "libdata/batches/detection_batches.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/shards/detection_shard_reader.hpp"
#include "libdata/shards/detection_shard_writer.hpp"
#include "libdata/shards/h5.hpp"
#include "support/annotation_fixture.hpp"
#include "support/test_support.hpp"

namespace an = timclr::annotations;
namespace b = timclr::batches;
namespace sh = timclr::shards;
namespace h5 = timclr::shards::h5;
using timclr::test::ScratchDir;

namespace {

// Planted pattern: every box is a rectangle of its own colour and its own depth on a flat
// background (colour 40, depth 500 mm); no two boxes of an image overlap.
const cv::Vec3b kColours[] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {255, 255, 0}, {255, 0, 255}, {0, 255, 255}};
constexpr int kBoxesPerImage = 3;
constexpr int kCategoryIds[] = {3, 7};

std::uint16_t box_depth(int colour) { return static_cast<std::uint16_t>(1000 + 700 * colour); }

// `images` images of width x height written under dir/"src" and shard-ed at `size` into dir/"shards".
an::Dataset planted_dataset(const ScratchDir& dir, int images, int width, int height, bool depth) {
  an::Dataset d;
  d.name = "planted";
  d.root = dir / "src";
  std::filesystem::create_directories(d.root);
  d.categories = {{kCategoryIds[0], "person", "person", ""}, {kCategoryIds[1], "head", "body-part", ""}};
  int annotation = 1;
  for (int i = 0; i < images; ++i) {
    cv::Mat rgb(height, width, CV_8UC3, cv::Scalar::all(40));
    cv::Mat dep(height, width, CV_16UC1, cv::Scalar(500));
    an::Image im;
    im.id = 10 + i;
    im.rgb = "rgb-" + std::to_string(i) + ".png";
    im.width = width;
    im.height = height;
    for (int k = 0; k < kBoxesPerImage; ++k) {
      const int colour = (i + k) % 6;
      const int w = width / 5 + 3 * k + i % 4, h = height / 3 + 5 * k;
      const int x = 4 + k * (width / kBoxesPerImage) + (i % 3), y = 3 + (i * 7 + k * 11) % (height - h - 6);
      rgb(cv::Rect(x, y, w, h)).setTo(cv::Scalar(kColours[colour][0], kColours[colour][1], kColours[colour][2]));
      dep(cv::Rect(x, y, w, h)).setTo(box_depth(colour));
      an::Annotation a;
      a.id = annotation++;
      a.image_id = im.id;
      a.category_id = kCategoryIds[k % 2];
      a.x = x, a.y = y, a.w = w, a.h = h;
      d.annotations.push_back(a);
    }
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    cv::imwrite((d.root / im.rgb).string(), bgr);
    if (depth) {
      im.depth = "depth-" + std::to_string(i) + ".png";
      cv::imwrite((d.root / im.depth).string(), dep);
    }
    d.images.push_back(im);
  }
  return d;
}

std::filesystem::path planted_shards(const ScratchDir& dir, int images, int size, bool depth = true, int width = 200,
                                     int height = 150, int per_shard = 4) {
  timclr::test::write_shards(planted_dataset(dir, images, width, height, depth), dir / "shards", size, per_shard);
  return dir / "shards";
}

b::DetectionBatchConfig quiet_config(int size) {
  b::DetectionBatchConfig c;
  c.batch_size = 4;
  c.threads = 1;
  c.seed = 7;
  c.augment.size = size;
  c.augment.flip = 0;
  c.augment.scale = 0;
  c.augment.translate = 0;
  c.augment.hsv_h = c.augment.hsv_s = c.augment.hsv_v = 0;
  c.augment.mosaic = 0;
  return c;
}

std::vector<b::DetectionBatch> whole_epoch(b::DetectionBatchIterator& it) {
  std::vector<b::DetectionBatch> out;
  while (auto batch = it.next()) out.push_back(std::move(*batch));
  return out;
}

cv::Vec3b rgb_at(const b::DetectionBatch& batch, std::size_t slot, int x, int y) {
  const auto s = static_cast<std::size_t>(batch.image_size), plane = s * s;
  const float* p = batch.rgb + slot * 3 * plane + static_cast<std::size_t>(y) * s + static_cast<std::size_t>(x);
  return {static_cast<uchar>(std::lround(p[0] * 255)), static_cast<uchar>(std::lround(p[plane] * 255)),
          static_cast<uchar>(std::lround(p[2 * plane] * 255))};
}

int depth_at(const b::DetectionBatch& batch, std::size_t slot, int x, int y) {
  const auto s = static_cast<std::size_t>(batch.image_size);
  return static_cast<int>(
      std::lround(batch.depth[slot * s * s + static_cast<std::size_t>(y) * s + static_cast<std::size_t>(x)] * 10000));
}

int colour_of(const cv::Vec3b& v) {
  for (int c = 0; c < 6; ++c)
    if (cv::norm(cv::Vec3i(v) - cv::Vec3i(kColours[c]), cv::NORM_INF) <= 3) return c;
  return -1;
}

// Every box of every image: its interior (2 px in) is one planted colour with that colour's
// depth, and a ring 3 px outside it holds almost none of that colour (the box is tight).
void expect_boxes_on_pattern(const std::vector<b::DetectionBatch>& batches, std::size_t* boxes_seen) {
  for (const auto& batch : batches) {
    const int s = batch.image_size;
    for (std::size_t k = 0; k < batch.box_count(); ++k) {
      const float* row = batch.boxes.data() + 6 * k;
      const auto slot = static_cast<std::size_t>(row[0]);
      const double x0 = row[2] - row[4] / 2, x1 = row[2] + row[4] / 2, y0 = row[3] - row[5] / 2,
                   y1 = row[3] + row[5] / 2;
      ASSERT_GE(x0, -1e-3);
      ASSERT_LE(x1, s + 1e-3);
      ASSERT_GE(y0, -1e-3);
      ASSERT_LE(y1, s + 1e-3);
      if (row[4] < 8 || row[5] < 8) continue;  // too thin to have an interior after resampling
      std::map<int, int> colours;
      int total = 0, depth_match = 0;
      for (int y = static_cast<int>(std::ceil(y0)) + 2; y < static_cast<int>(y1) - 2; ++y)
        for (int x = static_cast<int>(std::ceil(x0)) + 2; x < static_cast<int>(x1) - 2; ++x) {
          ++colours[colour_of(rgb_at(batch, slot, x, y))];
          ++total;
        }
      ASSERT_GT(total, 0);
      const auto best = std::max_element(colours.begin(), colours.end(),
                                         [](const auto& a, const auto& c) { return a.second < c.second; });
      ASSERT_NE(best->first, -1) << "box " << k << " of batch " << batch.index << " covers no planted colour";
      EXPECT_GE(best->second, 0.95 * total) << "box " << k << " interior is not one colour";
      for (int y = static_cast<int>(std::ceil(y0)) + 2; y < static_cast<int>(y1) - 2; ++y)
        for (int x = static_cast<int>(std::ceil(x0)) + 2; x < static_cast<int>(x1) - 2; ++x)
          depth_match += depth_at(batch, slot, x, y) == box_depth(best->first);
      EXPECT_GE(depth_match, 0.95 * total) << "box " << k << ": depth is not the box's planted depth";
      int ring = 0, ring_same = 0;
      auto probe = [&](int x, int y) {
        if (x < 0 || y < 0 || x >= s || y >= s) return;
        ++ring;
        ring_same += colour_of(rgb_at(batch, slot, x, y)) == best->first;
      };
      for (int x = static_cast<int>(x0) + 3; x < static_cast<int>(x1) - 3; ++x) {
        probe(x, static_cast<int>(std::floor(y0)) - 3);
        probe(x, static_cast<int>(std::ceil(y1)) + 2);
      }
      for (int y = static_cast<int>(y0) + 3; y < static_cast<int>(y1) - 3; ++y) {
        probe(static_cast<int>(std::floor(x0)) - 3, y);
        probe(static_cast<int>(std::ceil(x1)) + 2, y);
      }
      EXPECT_LE(ring_same, 0.05 * ring + 1) << "box " << k << " of batch " << batch.index << " is not tight";
      ++*boxes_seen;
    }
  }
}

}  // namespace

TEST(DetectionShardReader, RecordsMatchTheDataset) {
  ScratchDir dir("det-batches");
  const an::Dataset d = planted_dataset(dir, 5, 200, 150, true);
  timclr::test::write_shards(d, dir / "shards", 128, 2);
  const sh::DetectionShardReader reader(dir / "shards");
  ASSERT_EQ(reader.size(), 5u);
  EXPECT_EQ(reader.image_size(), 128);
  EXPECT_EQ(reader.category_ids(), (std::vector<int>{3, 7}));
  const sh::DetectionRecord r = reader.read(3);  // second shard
  EXPECT_EQ(r.image_id, d.images[3].id);
  EXPECT_EQ(r.source_width, 200);
  EXPECT_EQ(r.source_height, 150);
  EXPECT_EQ(r.rgb.type(), CV_8UC3);
  ASSERT_EQ(r.depth.type(), CV_16UC1);
  ASSERT_EQ(r.boxes.size(), static_cast<std::size_t>(kBoxesPerImage));
  const an::Annotation& a = d.annotations[3 * kBoxesPerImage + 1];
  EXPECT_NEAR(r.boxes[1][0], a.x * r.letterbox.scale + r.letterbox.pad_x, 1e-3);
  EXPECT_NEAR(r.boxes[1][3], a.h * r.letterbox.scale, 1e-3);
  EXPECT_EQ(r.categories[1], a.category_id);
  // RGB order: the centre of box 1 has its planted colour, depth its planted depth.
  const int cx = static_cast<int>(r.boxes[1][0] + r.boxes[1][2] / 2),
            cy = static_cast<int>(r.boxes[1][1] + r.boxes[1][3] / 2);
  EXPECT_EQ(r.rgb.at<cv::Vec3b>(cy, cx), kColours[(3 + 1) % 6]);
  EXPECT_EQ(r.depth.at<std::uint16_t>(cy, cx), box_depth((3 + 1) % 6));
  EXPECT_THROW(reader.read(5), timclr::DataError);
}

TEST(DetectionShardReader, ReadsUncompressedShards) {
  ScratchDir dir("det-batches");
  const an::Dataset d = planted_dataset(dir, 3, 120, 90, true);
  sh::DetectionShardOptions o;
  o.size = 64;
  o.deflate = 0;
  sh::write_detection_shards(d, dir / "raw", o);
  o.deflate = 6;
  sh::write_detection_shards(d, dir / "deflated", o);
  const sh::DetectionShardReader raw(dir / "raw"), deflated(dir / "deflated");
  for (std::size_t i = 0; i < 3; ++i) {
    const sh::DetectionRecord a = raw.read(i), c = deflated.read(i);
    EXPECT_EQ(cv::norm(a.rgb, c.rgb, cv::NORM_INF), 0);
    EXPECT_EQ(cv::norm(a.depth, c.depth, cv::NORM_INF), 0);
    EXPECT_GT(cv::countNonZero(a.depth), 0);
  }
}

TEST(DetectionShardReader, CorruptImageChunkNamesShardAndImage) {
  ScratchDir dir("det-batches");
  const auto shards = planted_shards(dir, 3, 64);
  haddr_t address = 0;
  hsize_t bytes = 0;
  {
    const h5::Handle f = h5::open_file(shards / "det-00000.h5");
    const h5::Handle rgb = h5::open_dataset(f, "rgb");
    const hsize_t offset[4] = {1, 0, 0, 0};
    unsigned mask = 0;
    ASSERT_GE(H5Dget_chunk_info_by_coord(rgb.id(), offset, &mask, &address, &bytes), 0);
  }
  {
    std::fstream file(shards / "det-00000.h5", std::ios::in | std::ios::out | std::ios::binary);
    file.seekp(static_cast<std::streamoff>(address + bytes / 4));
    const std::string garbage(static_cast<std::size_t>(bytes / 2), '\x5a');
    file.write(garbage.data(), static_cast<std::streamsize>(garbage.size()));
  }
  const sh::DetectionShardReader reader(shards);
  EXPECT_NO_THROW(reader.read(0));
  try {
    reader.read(1);
    FAIL() << "a corrupt chunk was read";
  } catch (const timclr::DataError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("det-00000.h5"), std::string::npos) << what;
    EXPECT_NE(what.find("image 1 (id 11)"), std::string::npos) << what;
  }
}

TEST(DetectionShardReader, ToleratesUnknownManifestKeys) {
  ScratchDir dir("det-batches");
  const auto shards = planted_shards(dir, 2, 64);
  nlohmann::json m = timclr::read_json(shards / "manifest.json");
  m["verified_digests"] = {{"algorithm", "xxh3-128"}};
  m["shards"][0]["extra"] = 1;
  std::ofstream(shards / "manifest.json") << m.dump();
  EXPECT_EQ(sh::DetectionShardReader(shards).size(), 2u);
}

TEST(DetectionShardReader, ErrorsNameTheShardFile) {
  ScratchDir dir("det-batches");
  const auto shards = planted_shards(dir, 6, 64);
  auto expect_error_naming = [&](const std::string& needle) {
    try {
      sh::DetectionShardReader reader(shards);
      FAIL() << "no error";
    } catch (const timclr::DataError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  const nlohmann::json original = timclr::read_json(shards / "manifest.json");
  nlohmann::json m = original;
  m["shards"][1]["images"] = 3;  // det-00001.h5 holds 2
  std::ofstream(shards / "manifest.json") << m.dump();
  expect_error_naming("det-00001.h5");
  m = original;
  m["size"] = 96;  // the shards are 64 px: caught before any plane is allocated
  std::ofstream(shards / "manifest.json") << m.dump();
  expect_error_naming("det-00000.h5");
  std::ofstream(shards / "manifest.json") << original.dump();
  std::filesystem::resize_file(shards / "det-00001.h5", 100);
  expect_error_naming("det-00001.h5");
  std::filesystem::remove(shards / "manifest.json");
  expect_error_naming("manifest.json");
}

TEST(DetectionAugment, TinyBoxRule) {
  b::DetectionAugmentConfig c;  // min side 2 px, at least 20 % of the area left
  const cv::Rect region(0, 0, 100, 100);
  const b::AxisAffine identity;
  auto kept = [&](std::array<float, 4> box) { return b::transform_box(box, identity, region, c).has_value(); };
  EXPECT_TRUE(kept({10, 10, 20, 20}));
  EXPECT_FALSE(kept({50, 10, 1.5f, 50}));   // narrower than 2 px, wholly visible
  EXPECT_TRUE(kept({50, 10, 2, 50}));       // exactly 2 px
  EXPECT_FALSE(kept({98.5f, 10, 20, 20}));  // clipped to 1.5 px
  EXPECT_FALSE(kept({-17, 10, 20, 20}));    // 3 px of 20 left: 15 % of the area
  EXPECT_TRUE(kept({-15, 10, 20, 20}));     // 5 px of 20 left: 25 %
  const auto flipped = b::transform_box({10, 20, 30, 40}, {-1, 100, 2, 5}, region, c);
  ASSERT_TRUE(flipped.has_value());
  EXPECT_FLOAT_EQ((*flipped)[0], 60);  // x in [60, 90] after x' = 100 - x
  EXPECT_FLOAT_EQ((*flipped)[1], 45);
  EXPECT_FLOAT_EQ((*flipped)[2], 30);
  EXPECT_FLOAT_EQ((*flipped)[3], 55);  // [45, 125] clipped to 100
}

TEST(DetectionBatches, BoxesStayOnTheirPixelsThroughEveryGeometricStep) {
  ScratchDir dir("det-batches");
  const sh::DetectionShardReader reader(planted_shards(dir, 8, 128));
  struct Step {
    const char* name;
    double flip, scale, translate, mosaic;
    int size;
  };
  const Step steps[] = {{"none", 0, 0, 0, 0, 128},        {"flip", 1, 0, 0, 0, 128},   {"scale", 0, 0.5, 0, 0, 128},
                        {"translate", 0, 0, 0.3, 0, 128}, {"resize", 0, 0, 0, 0, 160}, {"all", 0.5, 0.5, 0.2, 0, 144},
                        {"mosaic", 0.5, 0.3, 0, 1, 160}};
  for (const Step& step : steps) {
    SCOPED_TRACE(step.name);
    b::DetectionBatchConfig c = quiet_config(step.size);
    c.augment.flip = step.flip;
    c.augment.scale = step.scale;
    c.augment.translate = step.translate;
    c.augment.mosaic = step.mosaic;
    b::DetectionBatchIterator it(reader, c);
    std::size_t seen = 0;
    std::size_t most_in_one_image = 0;
    for (std::uint64_t epoch = 0; epoch < 2; ++epoch) {
      it.start_epoch(epoch);
      const auto batches = whole_epoch(it);
      expect_boxes_on_pattern(batches, &seen);
      for (const auto& batch : batches) {
        std::map<int, std::size_t> per_slot;
        for (std::size_t k = 0; k < batch.box_count(); ++k) ++per_slot[static_cast<int>(batch.boxes[6 * k])];
        for (const auto& [slot, n] : per_slot) most_in_one_image = std::max(most_in_one_image, n);
      }
    }
    EXPECT_GE(seen, 8u * kBoxesPerImage / 2) << "too few boxes were checked";
    if (step.mosaic == 1) {  // more boxes in one image than any source image has: other tiles'
      EXPECT_GT(most_in_one_image, static_cast<std::size_t>(kBoxesPerImage))
          << "the mosaic did not bring in the other tiles' boxes";
    }
    if (std::string(step.name) == "none" || std::string(step.name) == "flip") {
      EXPECT_EQ(seen, 2u * 8 * kBoxesPerImage) << "a box was lost without any clipping";
    }
  }
}

TEST(DetectionBatches, MosaicKeepsObjectsAtTheirSingleImageScale) {
  // YOLOv5's mosaic places four full-size images and crops back to S: box areas follow those of
  // single images (the same zoom range), up to what clipping at the tile edges trims. Tiles
  // scaled to S/2 made them 4x smaller (mean log area lower by log 4 = 1.39).
  ScratchDir dir("det-batches");
  const sh::DetectionShardReader reader(planted_shards(dir, 12, 128));
  // Log areas of every batch box over 8 epochs, at the default zoom, shift and flip.
  const auto log_areas = [&](double mosaic, double scale) {
    b::DetectionBatchConfig c;
    c.batch_size = 4;
    c.threads = 1;
    c.seed = 3;
    c.augment.size = 128;
    c.augment.scale = scale;
    c.augment.mosaic = mosaic;
    b::DetectionBatchIterator it(reader, c);
    std::vector<double> out;
    for (std::uint64_t epoch = 0; epoch < 8; ++epoch) {
      it.start_epoch(epoch);
      for (const auto& batch : whole_epoch(it))
        for (std::size_t k = 0; k < batch.box_count(); ++k)
          out.push_back(std::log(static_cast<double>(batch.boxes[6 * k + 4]) * batch.boxes[6 * k + 5]));
    }
    EXPECT_GT(out.size(), 100u);
    std::sort(out.begin(), out.end());
    return out;
  };
  const auto quantile = [](const std::vector<double>& v, double q) {
    return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
  };
  const auto mean = [](const std::vector<double>& v) {
    return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  };
  const auto single = log_areas(0, 0.5), mosaic = log_areas(1, 0.5);
  // These boxes are large (a fifth of the width, a third of the height), so the tile edges clip
  // about half of the mosaic's, as YOLOv5's mosaic does, and clip the most at the largest zooms:
  // measured, the mosaic's mean log area is 0.45 below the single images' and its 90th
  // percentile 0.24 below. Tolerances: 0.5 for the mean (area x 1.65), 0.3 for the 90th
  // percentile (x 1.35). Half-size tiles sat a further log 4 = 1.39 lower on both.
  EXPECT_NEAR(quantile(mosaic, 0.9), quantile(single, 0.9), 0.3) << "90th percentile of log box area";
  EXPECT_NEAR(mean(mosaic), mean(single), 0.5) << "mean log box area";
  // At zoom 1 an unclipped mosaic box has exactly its single-image area.
  const auto single1 = log_areas(0, 0), mosaic1 = log_areas(1, 0);
  std::size_t exact = 0;
  for (const double a : mosaic1)
    exact += std::any_of(single1.begin(), single1.end(), [a](double s) { return std::abs(a - s) < 1e-4; });
  EXPECT_GT(exact, mosaic1.size() / 3) << exact << " of " << mosaic1.size() << " mosaic boxes at full size";
}

TEST(DetectionBatches, CrowdRegionsAreNeverTrainingTargets) {
  ScratchDir dir("det-batches");
  auto d = planted_dataset(dir, 6, 200, 150, true);
  int crowds = 0;
  for (std::size_t k = 0; k < d.annotations.size(); k += kBoxesPerImage) d.annotations[k + 1].iscrowd = 1, ++crowds;
  timclr::test::write_shards(d, dir / "shards", 128, 4);
  const sh::DetectionShardReader reader(dir / "shards");
  std::size_t stored = 0;
  for (std::size_t i = 0; i < reader.size(); ++i)
    for (auto c : reader.read_labels(i).crowd) stored += c;
  EXPECT_EQ(stored, static_cast<std::size_t>(crowds));
  b::DetectionBatchIterator it(reader, quiet_config(128));  // no geometric step: no box is clipped away
  it.start_epoch(0);
  std::size_t boxes = 0;
  for (const auto& batch : whole_epoch(it)) boxes += batch.box_count();
  EXPECT_EQ(boxes, 6u * (kBoxesPerImage - 1));
}

TEST(DetectionBatches, DepthValuesAreInputValuesOrZero) {
  ScratchDir dir("det-batches");
  const sh::DetectionShardReader reader(planted_shards(dir, 8, 96));
  std::set<int> allowed = {0};
  for (std::size_t i = 0; i < reader.size(); ++i) {
    const cv::Mat d = reader.read(i).depth;
    allowed.insert(d.begin<std::uint16_t>(), d.end<std::uint16_t>());
  }
  b::DetectionBatchConfig c;  // every default step on, mosaic half the time
  c.threads = 2;
  c.batch_size = 3;
  c.augment.size = 112;
  c.augment.mosaic = 0.5;
  b::DetectionBatchIterator it(reader, c);
  std::set<int> seen;
  for (const auto& batch : whole_epoch(it)) {
    const std::size_t n = batch.size() * 112 * 112;
    for (std::size_t k = 0; k < n; ++k) {
      const float v = batch.depth[k] * 10000;  // exact up to float rounding of mm / 10000
      ASSERT_NEAR(v, std::round(v), 0.01) << "interpolated depth " << v;
      const int mm = static_cast<int>(std::lround(v));
      ASSERT_TRUE(allowed.count(mm)) << mm << " mm is not an input depth";
      seen.insert(mm);
    }
  }
  EXPECT_GT(seen.size(), 4u);  // the box depths made it through
}

TEST(DetectionBatches, PaddingStaysPaddingThroughResamplingAndHsv) {
  ScratchDir dir("det-batches");
  const sh::DetectionShardReader reader(planted_shards(dir, 6, 128, true, 200, 120));  // wide: rows of padding
  b::DetectionBatchConfig c;
  c.batch_size = 6;
  c.augment.size = 128;
  c.augment.mosaic = 0;
  c.augment.hsv_v = 0.9;
  c.augment.translate = 0.3;
  b::DetectionBatchIterator it(reader, c);
  const auto batch = it.next();
  ASSERT_TRUE(batch);
  std::size_t padding = 0, content_grey = 0, content = 0;
  for (std::size_t slot = 0; slot < batch->size(); ++slot)
    for (int y = 0; y < 128; ++y)
      for (int x = 0; x < 128; ++x) {
        const cv::Vec3b v = rgb_at(*batch, slot, x, y);
        if (depth_at(*batch, slot, x, y) == 0) {  // background and boxes all have depth > 0
          ASSERT_EQ(v, cv::Vec3b(114, 114, 114)) << "padding pixel (" << x << ", " << y << ") changed";
          ++padding;
        } else {
          ++content;
          content_grey += v == cv::Vec3b(114, 114, 114);
        }
      }
  EXPECT_GT(padding, 6u * 128 * 20);
  EXPECT_LT(content_grey, content / 100);
}

TEST(DetectionBatches, SameSeedSameBatchesForAnyThreadCount) {
  ScratchDir dir("det-batches");
  const sh::DetectionShardReader reader(planted_shards(dir, 10, 96));
  auto run = [&](int threads, std::uint64_t seed) {
    b::DetectionBatchConfig c;
    c.threads = threads;
    c.seed = seed;
    c.batch_size = 4;
    c.augment.size = 96;
    c.augment.mosaic = 0.5;
    b::DetectionBatchIterator it(reader, c);
    std::vector<std::vector<float>> out;
    for (std::uint64_t epoch = 0; epoch < 2; ++epoch) {
      it.start_epoch(epoch);
      for (auto& batch : whole_epoch(it)) {
        const std::size_t n = batch.size() * 96 * 96;
        std::vector<float> flat(batch.rgb, batch.rgb + 3 * n);
        flat.insert(flat.end(), batch.depth, batch.depth + n);
        flat.insert(flat.end(), batch.boxes.begin(), batch.boxes.end());
        for (std::size_t i : batch.images) flat.push_back(static_cast<float>(i));
        out.push_back(std::move(flat));
        it.recycle(std::move(batch));
      }
    }
    return out;
  };
  const auto one = run(1, 3);
  ASSERT_EQ(one.size(), 6u);  // 3 batches (4, 4, 2) per epoch
  EXPECT_TRUE(one == run(2, 3));
  EXPECT_FALSE(one == run(2, 4));
}

TEST(DetectionBatches, RgbOnlyDatasetGivesZeroDepthFlagged) {
  ScratchDir dir("det-batches");
  const sh::DetectionShardReader reader(planted_shards(dir, 3, 64, false));
  EXPECT_TRUE(reader.read(0).depth.empty());
  b::DetectionBatchConfig c;
  c.augment.size = 64;
  c.augment.mosaic = 0.5;
  b::DetectionBatchIterator it(reader, c);
  const auto batch = it.next();
  ASSERT_TRUE(batch);
  EXPECT_EQ(batch->has_depth, (std::vector<std::uint8_t>{0, 0, 0}));
  for (std::size_t k = 0; k < 3u * 64 * 64; ++k) ASSERT_EQ(batch->depth[k], 0.0f);
  EXPECT_GT(batch->box_count(), 0u);
  const sh::DetectionShardReader with_depth(planted_shards(dir, 2, 64, true));
  b::DetectionBatchIterator it2(with_depth, c);
  EXPECT_EQ(it2.next()->has_depth, (std::vector<std::uint8_t>{1, 1}));
}

TEST(DetectionBatches, WritesIntoCallerBuffersAndNormalisesAsConfigured) {
  ScratchDir dir("det-batches");
  const sh::DetectionShardReader reader(planted_shards(dir, 4, 64));
  b::DetectionBatchConfig c = quiet_config(64);
  std::vector<float> rgb(4 * 3 * 64 * 64, -5), depth(4 * 64 * 64, -5);
  c.destination = [&](std::uint64_t, std::size_t, std::size_t images) {
    EXPECT_EQ(images, 4u);
    return b::DetectionDestination{rgb.data(), depth.data()};
  };
  b::DetectionBatchIterator it(reader, c);
  const auto batch = it.next();
  ASSERT_TRUE(batch);
  EXPECT_EQ(batch->rgb, rgb.data());
  EXPECT_TRUE(batch->rgb_storage.empty());
  // No augmentation: pixel (x, y) of slot 0 is the shard's pixel, v / 255 (no ImageNet stats).
  const sh::DetectionRecord r = reader.read(batch->images[0]);
  EXPECT_FLOAT_EQ(rgb[64 * 64 + 40 * 64 + 30], r.rgb.at<cv::Vec3b>(40, 30)[1] / 255.0f);
  EXPECT_FLOAT_EQ(depth[40 * 64 + 30], std::min(r.depth.at<std::uint16_t>(40, 30) / 10000.0f, 1.0f));
  b::DetectionBatchConfig imagenet = quiet_config(64);
  imagenet.augment.rgb_mean = {0.485f, 0.456f, 0.406f};
  imagenet.augment.rgb_std = {0.229f, 0.224f, 0.225f};
  b::DetectionBatchIterator it2(reader, imagenet);
  const auto normalised = it2.next();
  EXPECT_NEAR(normalised->rgb[64 * 64 + 40 * 64 + 30], (rgb[64 * 64 + 40 * 64 + 30] - 0.456f) / 0.224f, 1e-5);
}

TEST(DetectionBatches, BadConfigurationIsRejected) {
  ScratchDir dir("det-batches");
  const sh::DetectionShardReader reader(planted_shards(dir, 2, 64));
  b::DetectionBatchConfig c;
  c.batch_size = 0;
  EXPECT_THROW(b::DetectionBatchIterator(reader, c), timclr::DataError);
  c = {};
  c.augment.scale = 1.5;
  EXPECT_THROW(b::DetectionBatchIterator(reader, c), timclr::DataError);
  c = {};
  c.rank = 2;
  EXPECT_THROW(b::DetectionBatchIterator(reader, c), timclr::DataError);
}

TEST(DetectionBatches, FlipIsExactOnPixelsAndBoxes) {
  ScratchDir dir("det-batches");
  const sh::DetectionShardReader reader(planted_shards(dir, 4, 64));
  b::DetectionBatchConfig c = quiet_config(64);
  c.augment.flip = 1;
  b::DetectionBatchIterator it(reader, c);
  const auto batch = it.next();
  ASSERT_TRUE(batch);
  std::size_t row = 0;
  for (std::size_t slot = 0; slot < batch->size(); ++slot) {
    const sh::DetectionRecord r = reader.read(batch->images[slot]);
    for (int y = 0; y < 64; ++y)
      for (int x = 0; x < 64; ++x) {
        ASSERT_EQ(rgb_at(*batch, slot, x, y), r.rgb.at<cv::Vec3b>(y, 63 - x)) << x << ", " << y;
        ASSERT_EQ(depth_at(*batch, slot, x, y), r.depth.at<std::uint16_t>(y, 63 - x));
      }
    for (const auto& box : r.boxes) {
      const float* out = batch->boxes.data() + 6 * row++;
      ASSERT_EQ(out[0], static_cast<float>(slot));
      EXPECT_NEAR(out[2], 64 - (box[0] + box[2] / 2), 1e-4);
      EXPECT_NEAR(out[3], box[1] + box[3] / 2, 1e-4);
      EXPECT_NEAR(out[4], box[2], 1e-4);
      EXPECT_NEAR(out[5], box[3], 1e-4);
    }
  }
  EXPECT_EQ(row, batch->box_count());
}
