// Importers on generated fixtures, quirks included, and their per-file error handling.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "libdata/annotations/formats/exporter.hpp"
#include "libdata/annotations/formats/importer.hpp"
#include "libdata/annotations/operations/operations.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/synth/detection_synth.hpp"
#include "support/test_support.hpp"

namespace an = timclr::annotations;
namespace synth = timclr::synth;
using timclr::test::ScratchDir;

namespace {

struct Fixture {
  ScratchDir dir{"ann-import"};
  an::Dataset truth;
  an::ImportOptions options() const {
    an::ImportOptions o;
    o.root = dir.path();
    return o;
  }
};

std::unique_ptr<Fixture> make(const std::string& format, int images = 10, bool full_hd = false) {
  auto f = std::make_unique<Fixture>();
  synth::DetectionSynthOptions o;
  o.out = f->dir.path();
  o.images = images;
  o.full_hd = full_hd;
  for (const auto& s : synth::detection_synthesizers())
    if (format == s.name) f->truth = s.run(o);
  return f;
}

void expect_matches_truth(const an::Dataset& truth, const an::ImportResult& r) {
  EXPECT_TRUE(r.report.skipped.empty()) << r.report.summary();
  const auto diffs = an::box_differences(truth, r.dataset, 1e-6);
  EXPECT_TRUE(diffs.empty()) << diffs.front();
  ASSERT_EQ(r.dataset.images.size(), truth.images.size());
  for (std::size_t k = 0; k < truth.images.size(); ++k) {
    const auto& want = truth.images[k];
    const auto& got = r.dataset.images[k];
    EXPECT_EQ(got.rgb, want.rgb);
    EXPECT_EQ(got.depth, want.depth);
    EXPECT_EQ(got.depth_jet, want.depth_jet);
    EXPECT_EQ(got.group, want.group) << got.rgb;
    EXPECT_EQ(got.tags, want.tags) << got.rgb;
    EXPECT_EQ(got.width, want.width);
  }
}

bool any_reason_contains(const an::ImportReport& r, const std::string& text) {
  for (const auto& s : r.skipped)
    if (s.reason.find(text) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST(AnnotationsImport, MaMatchesTheGeneratedTruth) {
  auto f = make("ma", 14);
  expect_matches_truth(f->truth, an::import_ma(f->options()));
}

TEST(AnnotationsImport, MaReadsPedestrianAsPersonAndSaysSo) {
  auto f = make("ma", 8);
  const auto r = an::import_ma(f->options());
  EXPECT_EQ(r.dataset.category_named("pedestrian"), nullptr);
  ASSERT_NE(r.dataset.category_named("person"), nullptr);
  ASSERT_FALSE(r.report.notes.empty());
  EXPECT_NE(r.report.notes[0].find("old class name pedestrian -> person"), std::string::npos) << r.report.notes[0];
}

TEST(AnnotationsImport, MaFramesWithoutObjectKeyAreImagesWithoutBoxes) {
  auto f = make("ma", 10);
  const auto r = an::import_ma(f->options());
  int image_id = 0;
  for (const auto& im : r.dataset.images)
    if (im.rgb == "Images_RGB/seq3_000004.png") image_id = im.id;
  ASSERT_NE(image_id, 0);
  for (const auto& a : r.dataset.annotations) EXPECT_NE(a.image_id, image_id);
}

TEST(AnnotationsImport, MaDepthMinusOneMeansUnknown) {
  auto f = make("ma", 10);
  const auto r = an::import_ma(f->options());
  std::size_t unknown = 0;
  for (const auto& a : r.dataset.annotations) unknown += !a.depth_m;
  EXPECT_GT(unknown, 0u);
  EXPECT_LT(unknown, r.dataset.annotations.size());
}

TEST(AnnotationsImport, MaImageSetsBecomeTestSetTags) {
  auto f = make("ma", 14);
  const auto r = an::import_ma(f->options());
  std::size_t ts1 = 0, ts2 = 0;
  for (const auto& im : r.dataset.images) ts1 += im.has_tag("testset:TS1"), ts2 += im.has_tag("testset:TS2");
  EXPECT_EQ(ts1, 2u);
  EXPECT_EQ(ts2, 8u);
}

TEST(AnnotationsImport, MaBoxesRecordTheirSourceFileAndLine) {
  auto f = make("ma", 3);
  const auto r = an::import_ma(f->options());
  ASSERT_FALSE(r.dataset.annotations.empty());
  EXPECT_EQ(r.dataset.annotations[0].source_file, "Annotations_RGB/seq1_000000.yml");
  EXPECT_EQ(r.dataset.annotations[0].source_line, 10);  // the "name:" line of the first object
}

TEST(AnnotationsImport, IodQhdRescalesFullHdCoordinatesAndSaysSo) {
  auto f = make("iod", 8);
  const auto r = an::import_iod(f->options());
  expect_matches_truth(f->truth, r);
  ASSERT_EQ(r.report.notes.size(), 1u);
  EXPECT_NE(r.report.notes[0].find("rescaled to 960x540"), std::string::npos) << r.report.notes[0];
}

TEST(AnnotationsImport, IodFullHdKeepsCoordinates) {
  auto f = make("iod", 2, true);
  const auto r = an::import_iod(f->options());
  expect_matches_truth(f->truth, r);
  EXPECT_TRUE(r.report.notes.empty());
}

TEST(AnnotationsImport, IodWithoutImagesUsesTheQhdFolderSize) {
  auto f = make("iod", 4);
  auto o = f->options();
  o.check_images = false;
  std::filesystem::remove_all(f->dir / "ImagesQhd/frame_000000.png");
  expect_matches_truth(f->truth, an::import_iod(o));
}

TEST(AnnotationsImport, IodSequenceListsBecomeGroups) {
  auto f = make("iod", 8);
  const auto r = an::import_iod(f->options());
  EXPECT_EQ(r.dataset.images.front().group, "seq0");
  EXPECT_EQ(r.dataset.images.back().group, "seq3");
}

TEST(AnnotationsImport, VocMatchesTheGeneratedTruth) {
  auto f = make("voc", 12);
  const auto r = an::import_voc(f->options());
  expect_matches_truth(f->truth, r);
  ASSERT_EQ(r.dataset.categories.size(), 6u);
  EXPECT_EQ(r.dataset.categories[0].supercategory, "body-part");
}

TEST(AnnotationsImport, YoloMatchesTheGeneratedTruthToAPixel) {
  auto f = make("yolo", 12);
  const auto r = an::import_yolo(f->options());
  EXPECT_TRUE(r.report.skipped.empty()) << r.report.summary();
  const auto diffs = an::box_differences(f->truth, r.dataset, 0.01);
  EXPECT_TRUE(diffs.empty()) << diffs.front();
}

TEST(AnnotationsImport, CocoMatchesTheGeneratedTruth) {
  auto f = make("coco", 12);
  expect_matches_truth(f->truth, an::import_coco(f->options()));
}

TEST(AnnotationsImport, UsarTestSetListsBecomeTags) {
  auto f = make("voc", 12);
  const auto r = an::import_voc(f->options());
  std::set<std::string> seen;
  for (const auto& im : r.dataset.images)
    for (const auto& t : im.tags) seen.insert(t);
  EXPECT_EQ(seen, (std::set<std::string>{"testset:TS1", "testset:TS2", "testset:TS3"}));
}

TEST(AnnotationsImport, RegistryNamesEveryImporter) {
  std::vector<std::string> names;
  for (const auto& i : an::importers()) names.push_back(i.name);
  EXPECT_EQ(names, (std::vector<std::string>{"ma", "iod", "voc", "yolo", "coco"}));
  EXPECT_THROW(an::find_importer("kitti"), timclr::DataError);
}

TEST(AnnotationsImport, PathLeavingTheRootIsRejectedAndImportGoesOn) {
  auto f = make("ma", 4);
  const auto file = f->dir / "Annotations_RGB/seq1_000000.yml";
  std::string text = timclr::read_file(file);
  text.replace(text.find("\"seq1_000000.png\""), 17, "\"../../etc/passwd\"");
  timclr::write_file_atomic(file, text);
  const auto r = an::import_ma(f->options());
  ASSERT_EQ(r.report.skipped.size(), 1u);
  EXPECT_NE(r.report.skipped[0].reason.find("Annotations_RGB/seq1_000000.yml: image path '../../etc/passwd'"),
            std::string::npos)
      << r.report.skipped[0].reason;
  EXPECT_EQ(r.dataset.images.size(), 3u);
}

TEST(AnnotationsImport, BoxOutsideTheImageIsClippedWithAWarning) {
  auto f = make("ma", 2);
  const auto file = f->dir / "Annotations_RGB/seq1_000000.yml";
  const std::string text = timclr::read_file(file);
  const auto at = text.find("xmax: ") + 6;
  timclr::write_file_atomic(file, text.substr(0, at) + "1200" + text.substr(text.find('\n', at)));
  const auto r = an::import_ma(f->options());
  EXPECT_EQ(r.report.clipped, 1u);
  ASSERT_EQ(r.report.warnings.size(), 1u);
  EXPECT_NE(r.report.warnings[0].find("seq1_000000.yml:10: box"), std::string::npos) << r.report.warnings[0];
  const auto& a = r.dataset.annotations[0];
  EXPECT_EQ(a.x + a.w, 960);
}

TEST(AnnotationsImport, BoxOutsideTheImageIsRejectedWhenStrict) {
  auto f = make("ma", 2);
  const auto file = f->dir / "Annotations_RGB/seq1_000000.yml";
  const std::string text = timclr::read_file(file);
  const auto at = text.find("xmax: ") + 6;
  timclr::write_file_atomic(file, text.substr(0, at) + "1200" + text.substr(text.find('\n', at)));
  auto o = f->options();
  o.strict = true;
  const auto r = an::import_ma(o);
  EXPECT_TRUE(any_reason_contains(r.report, "seq1_000000.yml:10: box")) << r.report.summary();
  EXPECT_EQ(r.dataset.images.size(), 1u);
}

TEST(AnnotationsImport, ZeroSizeBoxNamesFileAndLine) {
  auto f = make("voc", 2);
  const auto file = f->dir / "Annotations/usar_s0_0000.xml";
  std::string text = timclr::read_file(file);
  const auto x0 = text.find("<xmin>") + 6, x1 = text.find("<xmax>") + 6;
  const std::string xmin = text.substr(x0, text.find('<', x0) - x0);
  text.replace(x1, text.find('<', x1) - x1, std::to_string(std::stoi(xmin) - 5));
  timclr::write_file_atomic(file, text);
  const auto r = an::import_voc(f->options());
  EXPECT_TRUE(any_reason_contains(r.report, "Annotations/usar_s0_0000.xml:10: box has zero or negative size"))
      << r.report.summary();
}

TEST(AnnotationsImport, MissingImageIsSkippedWithItsName) {
  auto f = make("ma", 3);
  std::filesystem::remove(f->dir / "Images_RGB/seq3_000001.png");
  const auto r = an::import_ma(f->options());
  EXPECT_TRUE(any_reason_contains(r.report, "missing image")) << r.report.summary();
  EXPECT_EQ(r.dataset.images.size(), 2u);
}

TEST(AnnotationsImport, EightBitDepthImageIsRejected) {
  auto f = make("ma", 2);
  cv::imwrite((f->dir / "Images_Depth/seq1_000000.png").string(), cv::Mat(540, 960, CV_8UC1, cv::Scalar(9)));
  const auto r = an::import_ma(f->options());
  EXPECT_TRUE(any_reason_contains(r.report, "is 8-bit with 1 channel(s); expected 16-bit")) << r.report.summary();
}

TEST(AnnotationsImport, UnknownMaClassNamesTheClassAndLine) {
  auto f = make("ma", 2);
  const auto file = f->dir / "Annotations_RGB/seq1_000000.yml";
  std::string text = timclr::read_file(file);
  text.replace(text.find("name: pedestrian"), 16, "name: bicycle");
  timclr::write_file_atomic(file, text);
  const auto r = an::import_ma(f->options());
  EXPECT_TRUE(any_reason_contains(r.report, "seq1_000000.yml:10: unknown ma class 'bicycle'")) << r.report.summary();
}

TEST(AnnotationsImport, BrokenMaYamlNamesTheLineOpenCvStoppedAt) {
  auto f = make("ma", 2);
  const auto file = f->dir / "Annotations_RGB/seq1_000000.yml";
  std::string text = timclr::read_file(file);
  // Line 7 ("      height: 540") loses its colon: OpenCV's parser stops there.
  const auto at = text.find("height:");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 7, "height");
  timclr::write_file_atomic(file, text);
  const auto r = an::import_ma(f->options());
  ASSERT_EQ(r.report.skipped.size(), 1u) << r.report.summary();
  const std::string reason = r.report.skipped.front().reason;
  EXPECT_NE(reason.find("seq1_000000.yml:7: YAML does not parse: Missing ':'"), std::string::npos) << reason;
  EXPECT_EQ(reason.find("parseValue"), std::string::npos) << reason;
}

TEST(AnnotationsImport, SummaryCountsImportedAndSkipped) {
  auto f = make("ma", 4);
  timclr::write_file_atomic(f->dir / "Annotations_RGB/broken.yml", "%YAML:1.0\n---\nannotation: [1, 2\n");
  const auto r = an::import_ma(f->options());
  const std::string s = r.report.summary();
  EXPECT_NE(s.find("imported 4 images"), std::string::npos) << s;
  EXPECT_NE(s.find("skipped 1 file\n"), std::string::npos) << s;
  EXPECT_NE(s.find("Annotations_RGB/broken.yml"), std::string::npos) << s;
}

TEST(AnnotationsImport, DuplicateCocoImageIdsAreReported) {
  auto f = make("coco", 3);
  auto doc = timclr::read_json(f->dir / "annotations.json");
  doc["images"][1]["id"] = doc["images"][0]["id"];
  timclr::write_json_atomic(f->dir / "annotations.json", doc);
  const auto r = an::import_coco(f->options());
  EXPECT_TRUE(any_reason_contains(r.report, "annotations.json: images[1].id: duplicate image id 1"))
      << r.report.summary();
}

TEST(AnnotationsImport, SkippedCocoRecordsAreCountedAsRecordsOfOneFile) {
  auto f = make("coco", 4);
  auto doc = timclr::read_json(f->dir / "annotations.json");
  doc["images"][1]["width"] = -5;
  doc["images"][2]["width"] = -5;
  timclr::write_json_atomic(f->dir / "annotations.json", doc);
  const auto r = an::import_coco(f->options());
  const std::string s = r.report.summary();
  EXPECT_NE(s.find("from 1 file;"), std::string::npos) << s;
  // Two broken images, and the boxes that pointed at them: records, all of one file.
  EXPECT_NE(s.find(" records in 1 file\n"), std::string::npos) << s;
  EXPECT_EQ(s.find(" files\n"), std::string::npos) << s;
}

// A user's own COCO set keeps its identity: image and box ids and file names survive import and
// COCO export, so results written against either score against the other with pycocotools.
TEST(AnnotationsImport, CocoIdsAndFileNamesAreTheSources) {
  auto f = make("coco", 5);
  auto doc = timclr::read_json(f->dir / "annotations.json");
  std::map<int, int> renumbered;
  for (auto& im : doc["images"]) {
    const int id = im["id"].get<int>();
    renumbered[id] = 1000 + 7 * id;  // sparse and not starting at 1
    im["id"] = renumbered[id];
  }
  for (auto& a : doc["annotations"]) {
    a["image_id"] = renumbered.at(a["image_id"].get<int>());
    a["id"] = 50000 + a["id"].get<int>();
  }
  timclr::write_json_atomic(f->dir / "annotations.json", doc);
  const auto r = an::import_coco(f->options());
  ASSERT_EQ(r.dataset.images.size(), 5u) << r.report.summary();
  std::map<int, std::string> names;
  for (const auto& im : doc["images"]) names[im["id"].get<int>()] = im["file_name"].get<std::string>();
  for (const auto& im : r.dataset.images) {
    ASSERT_TRUE(names.count(im.id)) << im.id;
    EXPECT_EQ(im.file_name, names[im.id]);
  }
  std::set<int> box_ids;
  for (const auto& a : r.dataset.annotations) box_ids.insert(a.id);
  EXPECT_EQ(*box_ids.begin(), 50001);
  an::validate(r.dataset);
  // The dataset file keeps them, and the COCO export writes them back as they came.
  ScratchDir out("coco-export");
  an::write_dataset(out / "d.json", r.dataset);
  const auto back = an::read_dataset(out / "d.json");
  const auto exported = timclr::read_json(an::export_coco(back, out / "coco", {}));
  ASSERT_EQ(exported["images"].size(), doc["images"].size());
  for (std::size_t k = 0; k < doc["images"].size(); ++k) {
    EXPECT_EQ(exported["images"][k]["id"], doc["images"][k]["id"]);
    EXPECT_EQ(exported["images"][k]["file_name"], doc["images"][k]["file_name"]);
  }
  std::set<int> exported_boxes;
  for (const auto& a : exported["annotations"]) exported_boxes.insert(a["id"].get<int>());
  EXPECT_EQ(exported_boxes, box_ids);
  // Ids below 1 (which our records do not take) renumber every image, and say so.
  doc["images"][0]["id"] = 0;
  for (auto& a : doc["annotations"])
    if (a["image_id"] == renumbered.begin()->second) a["image_id"] = 0;
  timclr::write_json_atomic(f->dir / "annotations.json", doc);
  const auto zero = an::import_coco(f->options());
  ASSERT_EQ(zero.dataset.images.size(), 5u);
  EXPECT_EQ(zero.dataset.images[0].id, 1);
  ASSERT_FALSE(zero.report.notes.empty());
  EXPECT_NE(zero.report.notes.back().find("image ids renumbered 1..N"), std::string::npos);
}

// A COCO file_name that carries its folder ("images/x.png") under the default images/ folder
// looks for images/images/x.png: the skip says so and names --rgb-dir ., which then imports all.
// An --annotations path given from the working directory, not the root, says how to give it.
TEST(AnnotationsImport, CocoFileNamesWithTheirFolderGetAHintAndRgbDirDotReadsThem) {
  auto f = make("coco", 3);
  auto doc = timclr::read_json(f->dir / "annotations.json");
  for (auto& im : doc["images"]) {
    im["file_name"] = "images/" + im["file_name"].get<std::string>();
    im["depth_file"] = "depth/" + std::filesystem::path(im["file_name"].get<std::string>()).stem().string() + ".png";
  }
  timclr::write_json_atomic(f->dir / "annotations.json", doc);
  auto o = f->options();
  auto r = an::import_coco(o);
  EXPECT_TRUE(r.dataset.images.empty());
  EXPECT_TRUE(any_reason_contains(r.report, "images/images/")) << r.report.summary();
  EXPECT_TRUE(any_reason_contains(r.report, "give --rgb-dir .")) << r.report.summary();
  o.rgb_dir = ".";
  o.depth_dir = ".";
  r = an::import_coco(o);
  EXPECT_EQ(r.dataset.images.size(), 3u) << r.report.summary();
  EXPECT_EQ(r.dataset.images[0].file_name.rfind("images/", 0), 0u);

  ScratchDir other("ann-import-cwd");
  timclr::write_json_atomic(other / "mine.json", doc);
  const auto cwd = std::filesystem::current_path();
  std::filesystem::current_path(other.path());
  o.annotations_dir = "mine.json";
  const auto message = timclr::test::data_error_of([&] { an::import_coco(o); });
  std::filesystem::current_path(cwd);
  EXPECT_NE(message.find("--annotations is taken relative to --root"), std::string::npos) << message;
  EXPECT_NE(message.find((other / "mine.json").string()), std::string::npos) << message;
}

// Groups come from file-name prefixes; a set whose names share one prefix is one group, and the
// report says so, as a split that cannot follow its ratios does.
TEST(AnnotationsImport, GroupsAreReportedAndSplitsThatMissTheirRatiosWarn) {
  an::Dataset d;
  d.categories.push_back({1, "person", "person", {}});
  for (int k = 0; k < 60; ++k) {
    an::Image im;
    im.rgb = "images/frame_" + std::to_string(k) + ".png";
    im.group = "frame";
    im.width = im.height = 10;
    d.add_image(im);
  }
  const auto report = an::group_report(d);
  EXPECT_NE(report.find("60 images in 1 group"), std::string::npos) << report;
  EXPECT_NE(report.find("--group-by none"), std::string::npos) << report;
  an::SplitOptions o;
  o.ratios = {{"train", 0.65}, {"test", 0.35}};
  auto warnings = an::split_warnings(an::split(d, o), o);
  ASSERT_EQ(warnings.size(), 1u);  // train's 60 of 39 is within the one group's 60
  EXPECT_NE(warnings[0].find("split 'test' is empty (35 % asked)"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("`--group-by none`"), std::string::npos) << warnings[0];
  // Six groups of ten: 65/35 cannot be met closer than a group; 50/10 misses by more than one.
  for (int k = 0; k < 60; ++k) d.images[static_cast<std::size_t>(k)].group = "g" + std::to_string(k / 10);
  o.seed = 0;
  const auto six = an::split(d, o);
  const auto counts = an::count_splits(six);
  warnings = an::split_warnings(six, o);
  const auto train = counts.images.at("train");
  const bool off = std::abs(static_cast<double>(train) - 39.0) > 10.0;
  EXPECT_EQ(warnings.empty(), !off) << train;
  // Image by image, the ratio is met and nothing is said.
  o.by_group = false;
  EXPECT_TRUE(an::split_warnings(an::split(d, o), o).empty());
}
