// Conversions keep boxes: unified → COCO → unified and unified → YOLO → unified; exports open
// in the layouts their trainers expect (Ultralytics images/ + labels/, COCO with an images root).
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <set>

#include "libdata/annotations/formats/exporter.hpp"
#include "libdata/annotations/formats/importer.hpp"
#include "libdata/annotations/operations/operations.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/synth/detection_synth.hpp"
#include "support/annotation_fixture.hpp"
#include "support/test_support.hpp"

namespace an = timclr::annotations;
using timclr::test::imported_ma;
using timclr::test::ScratchDir;

namespace {

// Imports what an exporter wrote, from `annotations` with the images under `rgb_dir` /
// `depth_dir` of the source root, and checks that nothing was skipped and every box came back
// within a pixel.
an::ImportResult reimport(const an::Dataset& d, an::ImportResult (*import)(const an::ImportOptions&),
                          const std::filesystem::path& annotations, const std::string& rgb_dir,
                          const std::string& depth_dir) {
  an::ImportOptions o;
  o.root = d.root;
  o.annotations_dir = annotations.string();
  o.rgb_dir = rgb_dir;
  o.depth_dir = depth_dir;
  auto r = import(o);
  EXPECT_TRUE(r.report.skipped.empty()) << r.report.summary();
  const auto diffs = an::box_differences(d, r.dataset, 1.0);
  EXPECT_TRUE(diffs.empty()) << diffs.front();
  return r;
}

}  // namespace

TEST(AnnotationsRoundTrip, CocoKeepsBoxesGroupsAndTags) {
  ScratchDir dir("ann-rt");
  const an::Dataset d = imported_ma(dir, 10);
  an::export_coco(d, dir / "coco");
  const auto r = reimport(d, an::import_coco, dir / "coco/annotations.json", ".", ".");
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
  const auto r = reimport(d, an::import_yolo, dir / "yolo/labels", "Images_RGB", "Images_Depth");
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

namespace {

an::Dataset split_ma(const ScratchDir& dir, int images) {
  an::SplitOptions o;
  o.ratios = {{"train", 0.65}, {"test", 0.35}};
  return an::split(imported_ma(dir, images), o);
}

std::vector<std::filesystem::path> files_under(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (!e.is_directory()) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

TEST(AnnotationsExport, YoloImagePathsNameTheirLabelsTheUltralyticsWay) {
  ScratchDir dir("ann-yolo");
  const an::Dataset d = split_ma(dir, 12);
  an::export_yolo(d, dir / "yolo");
  const auto images = files_under(dir / "yolo/images");
  ASSERT_EQ(images.size(), d.images.size());
  std::set<std::string> splits;
  for (const auto& image : images) {
    // Ultralytics' rule: replace the last /images/ by /labels/ and the extension by .txt.
    std::string label = image.string();
    const auto at = label.rfind("/images/");
    ASSERT_NE(at, std::string::npos) << label;
    label.replace(at, 8, "/labels/");
    label = std::filesystem::path(label).replace_extension(".txt").string();
    EXPECT_TRUE(std::filesystem::is_regular_file(label)) << image << " has no label " << label;
    EXPECT_TRUE(std::filesystem::is_symlink(image)) << image;
    EXPECT_TRUE(std::filesystem::is_regular_file(image)) << image << " is a dangling link";
    splits.insert(image.parent_path().filename().string());
  }
  EXPECT_EQ(splits, (std::set<std::string>{"test", "train"}));
  EXPECT_EQ(files_under(dir / "yolo/labels").size(), images.size());
  const std::string yaml = timclr::read_file(dir / "yolo/data.yaml");
  EXPECT_NE(yaml.find("\ntrain: images/train\n"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("\ntest: images/test\n"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("\nval: images/test"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("path: \"" + std::filesystem::absolute(dir / "yolo").string() + "\""), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("names:\n  0: \"" + d.categories.front().name + "\""), std::string::npos) << yaml;
}

TEST(AnnotationsExport, YoloCopyImagesWritesFilesNotLinks) {
  ScratchDir dir("ann-yolo");
  const an::Dataset d = split_ma(dir, 4);
  an::ExportOptions o;
  o.images = an::ExportOptions::Images::kCopy;
  an::export_yolo(d, dir / "yolo", o);
  for (const auto& image : files_under(dir / "yolo/images")) {
    EXPECT_FALSE(std::filesystem::is_symlink(image)) << image;
    EXPECT_GT(std::filesystem::file_size(image), 0u) << image;
  }
  EXPECT_EQ(files_under(dir / "yolo/depth").size(), d.images.size());
}

TEST(AnnotationsExport, CocoFileNamesResolveAgainstTheImagesRootItStates) {
  ScratchDir dir("ann-coco");
  const an::Dataset d = split_ma(dir, 6);
  const auto j = timclr::read_json(an::export_coco(d, dir / "coco"));
  const std::string root = j["info"]["images_root"];
  EXPECT_EQ(root, "images");
  for (const auto& im : j["images"]) {
    EXPECT_TRUE(std::filesystem::is_regular_file(dir / "coco" / root / im["file_name"].get<std::string>()))
        << im["file_name"];
    EXPECT_TRUE(std::filesystem::is_regular_file(dir / "coco" / root / im["depth_file"].get<std::string>()))
        << im["depth_file"];
  }
}

TEST(AnnotationsExport, CocoWithoutImagesStatesTheSourceRoot) {
  ScratchDir dir("ann-coco");
  const an::Dataset d = split_ma(dir, 3);
  an::ExportOptions o;
  o.images = an::ExportOptions::Images::kNone;
  const auto j = timclr::read_json(an::export_coco(d, dir / "coco", o));
  const std::filesystem::path root = j["info"]["images_root"].get<std::string>();
  EXPECT_TRUE(root.is_absolute()) << root;
  EXPECT_FALSE(std::filesystem::exists(dir / "coco/images"));
  for (const auto& im : j["images"])
    EXPECT_TRUE(std::filesystem::is_regular_file(root / im["file_name"].get<std::string>())) << im["file_name"];
}

TEST(AnnotationsExport, YoloRefusesToWriteWithoutImages) {
  ScratchDir dir("ann-yolo");
  an::ExportOptions o;
  o.images = an::ExportOptions::Images::kNone;
  EXPECT_THROW(an::export_yolo(imported_ma(dir, 2), dir / "yolo", o), timclr::DataError);
}

TEST(ExporterRegistry, FindsEveryRowByItsNameAndNothingElse) {
  std::set<std::string> names;
  for (const auto& e : an::exporters()) {
    EXPECT_TRUE(names.insert(e.name).second) << "two rows named " << e.name;
    EXPECT_EQ(an::find_exporter(e.name), &e);
  }
  EXPECT_EQ(names, (std::set<std::string>{"coco", "yolo"}));
  EXPECT_EQ(an::find_exporter("kitti"), nullptr);
  EXPECT_EQ(an::exporter_names("|"), "coco|yolo");
}

TEST(ExporterRegistry, EachRowWritesItsLayoutAndRefusesNoImagesExactlyWhenItSaysSo) {
  ScratchDir dir("ann-rt");
  const an::Dataset d = imported_ma(dir, 3);
  for (const auto& e : an::exporters()) {
    const auto out = dir / "linked" / e.name;
    const std::string wrote = e.run(d, out, {});
    EXPECT_NE(wrote.find("images/ linked"), std::string::npos) << e.name << ": " << wrote;
    EXPECT_TRUE(std::filesystem::is_directory(out / "images")) << e.name;
    an::ExportOptions none;
    none.images = an::ExportOptions::Images::kNone;
    if (e.needs_images) {
      EXPECT_THROW(e.run(d, dir / "none" / e.name, none), timclr::DataError) << e.name;
    } else {
      EXPECT_NO_THROW(e.run(d, dir / "none" / e.name, none)) << e.name;
      EXPECT_FALSE(std::filesystem::exists(dir / "none" / e.name / "images")) << e.name;
    }
  }
}

TEST(AnnotationsRoundTrip, CocoKeepsTheSourcesSupercategoriesAndSaysWhatItMapsThemTo) {
  ScratchDir dir("ann-super");
  const an::Dataset d = imported_ma(dir, 4);
  an::export_coco(d, dir / "coco");
  // The user's own words: "human" for the people, and a "robot" class of supercategory "machine".
  auto coco = timclr::read_json(dir / "coco/annotations.json");
  for (auto& c : coco["categories"]) c["supercategory"] = "human";
  coco["categories"].push_back({{"id", 99}, {"name", "robot"}, {"supercategory", "machine"}});
  timclr::write_json_atomic(dir / "coco/annotations.json", coco);
  const auto r = reimport(d, an::import_coco, dir / "coco/annotations.json", ".", ".");
  for (const auto& c : r.dataset.categories) {
    EXPECT_EQ(c.source_supercategory, c.name == "robot" ? "machine" : "human") << c.name;
    EXPECT_TRUE(c.supercategory == "person" || c.supercategory == "body-part") << c.name;
  }
  // Kept through the unified file and written back by the COCO export.
  const auto again = an::from_json(an::to_json(r.dataset), "dataset.json");
  ASSERT_EQ(again.categories.size(), r.dataset.categories.size());
  EXPECT_EQ(again.categories.back().source_supercategory, "machine");
  an::export_coco(again, dir / "coco2");
  const auto written = timclr::read_json(dir / "coco2/annotations.json");
  std::set<std::string> supers;
  for (const auto& c : written["categories"]) supers.insert(c["supercategory"].get<std::string>());
  EXPECT_EQ(supers, (std::set<std::string>{"human", "machine"})) << written["categories"].dump();
}
