// Conversions keep boxes: unified → COCO → unified and unified → YOLO → unified.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "libdata/annotations/exporter.hpp"
#include "libdata/annotations/importer.hpp"
#include "libdata/annotations/operations.hpp"
#include "libdata/annotations/synth.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "support/annotation_fixture.hpp"
#include "support/test_support.hpp"

namespace an = timclr::annotations;
using timclr::test::imported_ma;
using timclr::test::ScratchDir;

TEST(AnnotationsRoundTrip, CocoKeepsBoxesGroupsAndTags) {
  ScratchDir dir("ann-rt");
  const an::Dataset d = imported_ma(dir, 10);
  an::export_coco(d, dir / "coco");
  an::ImportOptions o;
  o.root = d.root;
  o.annotations_dir = (dir / "coco/annotations.json").string();
  o.rgb_dir = ".";
  o.depth_dir = ".";
  const auto r = an::import_coco(o);
  EXPECT_TRUE(r.report.skipped.empty()) << r.report.summary();
  const auto diffs = an::box_differences(d, r.dataset, 1.0);
  EXPECT_TRUE(diffs.empty()) << diffs.front();
  ASSERT_EQ(r.dataset.images.size(), d.images.size());
  for (std::size_t k = 0; k < d.images.size(); ++k) {
    EXPECT_EQ(r.dataset.images[k].group, d.images[k].group);
    EXPECT_EQ(r.dataset.images[k].tags, d.images[k].tags);
    EXPECT_EQ(r.dataset.images[k].depth, d.images[k].depth);
  }
}

TEST(AnnotationsRoundTrip, YoloKeepsBoxesToAPixel) {
  ScratchDir dir("ann-rt");
  const an::Dataset d = imported_ma(dir, 10);
  an::export_yolo(d, dir / "yolo");
  an::ImportOptions o;
  o.root = d.root;
  o.annotations_dir = (dir / "yolo/labels").string();
  o.rgb_dir = "Images_RGB";
  o.depth_dir = "Images_Depth";
  const auto r = an::import_yolo(o);
  EXPECT_TRUE(r.report.skipped.empty()) << r.report.summary();
  const auto diffs = an::box_differences(d, r.dataset, 1.0);
  EXPECT_TRUE(diffs.empty()) << diffs.front();
  EXPECT_EQ(r.dataset.images.size(), d.images.size());  // images without boxes survive as empty files
}

TEST(AnnotationsRoundTrip, CocoExportFollowsPycocotoolsRules) {
  ScratchDir dir("ann-rt");
  const an::Dataset d = imported_ma(dir, 6);
  const auto j = timclr::read_json(an::export_coco(d, dir / "coco"));
  int expected_id = 1;
  for (const auto& a : j["annotations"]) {
    EXPECT_EQ(a["id"], expected_id++);
    EXPECT_DOUBLE_EQ(a["area"].get<double>(), a["bbox"][2].get<double>() * a["bbox"][3].get<double>());
    EXPECT_EQ(a["iscrowd"], 0);
  }
  EXPECT_EQ(j["categories"][0]["id"], 1);
  EXPECT_EQ(j["images"][0]["id"], 1);
}

TEST(AnnotationsRoundTrip, YoloExportRejectsCollidingStems) {
  ScratchDir dir("ann-rt");
  an::Dataset d = imported_ma(dir, 3);
  d.images[1].rgb = "other/" + std::filesystem::path(d.images[0].rgb).filename().string();
  EXPECT_THROW(an::export_yolo(d, dir / "yolo"), timclr::DataError);
}
