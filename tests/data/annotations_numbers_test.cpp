// Numbers beyond what a field can hold: each importer rejects them with the file (and line where
// the format has lines) instead of casting them (undefined) or wrapping them into a wrong value.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "libdata/annotations/formats/importer.hpp"
#include "libdata/annotations/formats/voc_xml.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/synth/detection_synth.hpp"
#include "support/test_support.hpp"

namespace an = timclr::annotations;
namespace synth = timclr::synth;
using timclr::test::ScratchDir;

namespace {

struct Fixture {
  ScratchDir dir{"ann-numbers"};
  an::ImportOptions options() const {
    an::ImportOptions o;
    o.root = dir.path();
    return o;
  }
};

std::unique_ptr<Fixture> make(const std::string& format, int images = 2) {
  auto f = std::make_unique<Fixture>();
  synth::DetectionSynthOptions o;
  o.out = f->dir.path();
  o.images = images;
  for (const auto& s : synth::detection_synthesizers())
    if (format == s.name) s.run(o);
  return f;
}

bool any_reason_contains(const an::ImportReport& r, const std::string& text) {
  for (const auto& s : r.skipped)
    if (s.reason.find(text) != std::string::npos) return true;
  return false;
}

// Replaces the value after the first `key` in `file` by `value`; returns the 1-based line.
long replace_value(const std::filesystem::path& file, const std::string& key, const std::string& end,
                   const std::string& value) {
  std::string text = timclr::read_file(file);
  const std::size_t at = text.find(key);
  EXPECT_NE(at, std::string::npos) << key;
  const std::size_t from = at + key.size();
  text.replace(from, text.find(end, from) - from, value);
  timclr::write_file_atomic(file, text);
  return 1 + std::count(text.begin(), text.begin() + static_cast<long>(at), '\n');
}

std::string yolo_import_error(const std::string& classes) {
  auto f = make("yolo");
  timclr::write_file_atomic(f->dir / "classes.txt", classes);
  try {
    an::import_yolo(f->options());
  } catch (const timclr::DataError& e) {
    return e.what();
  }
  return "no error";
}

nlohmann::json coco_doc(const Fixture& f) { return timclr::read_json(f.dir / "annotations.json"); }

an::ImportReport coco_import(const Fixture& f, const nlohmann::json& doc) {
  timclr::write_json_atomic(f.dir / "annotations.json", doc);
  return an::import_coco(f.options()).report;
}

}  // namespace

TEST(AnnotationsNumbers, VocSizeBeyondIntNamesFileAndLine) {
  for (const std::string value : {"1e300", "-1e20", "2147483648", "nan"}) {
    auto f = make("voc");
    const long line = replace_value(f->dir / "Annotations/usar_s0_0000.xml", "<width>", "<", value);
    const auto r = an::import_voc(f->options()).report;
    EXPECT_TRUE(any_reason_contains(r, "Annotations/usar_s0_0000.xml:" + std::to_string(line) + ": <width> is "))
        << value << ": " << r.summary();
    EXPECT_TRUE(any_reason_contains(r, "'" + value + "'")) << r.summary();
  }
}

TEST(AnnotationsNumbers, VocNegativeHugeHeightIsOutOfRange) {
  auto f = make("voc");
  const long line = replace_value(f->dir / "Annotations/usar_s0_0000.xml", "<height>", "<", "-1e20");
  const auto r = an::import_voc(f->options()).report;
  EXPECT_TRUE(
      any_reason_contains(r, "usar_s0_0000.xml:" + std::to_string(line) + ": <height> is out of range: '-1e20'"))
      << r.summary();
}

TEST(AnnotationsNumbers, VocWriterKeepsCoordinatesBeyondLongLong) {
  ScratchDir dir("ann-numbers");
  an::VocAnnotation a;
  a.width = 10, a.height = 10;
  a.objects.push_back({});
  a.objects[0].name = "person";
  a.objects[0].xmin = 1e20, a.objects[0].ymin = -1e20, a.objects[0].xmax = 2e20, a.objects[0].ymax = 1;
  timclr::write_file_atomic(dir / "a.xml", an::write_voc(a));
  const an::VocAnnotation back = an::read_voc(dir / "a.xml", "a.xml");
  ASSERT_EQ(back.objects.size(), 1u);
  EXPECT_DOUBLE_EQ(back.objects[0].xmin, 1e20);
  EXPECT_DOUBLE_EQ(back.objects[0].ymin, -1e20);
  EXPECT_DOUBLE_EQ(back.objects[0].xmax, 2e20);
}

TEST(AnnotationsNumbers, YoloDuplicateClassNameNamesTheLine) {
  EXPECT_EQ(yolo_import_error("head\nhand\nhead\n"), "classes.txt:3: duplicate class name 'head'");
}

TEST(AnnotationsNumbers, YoloBlankClassLineBeforeANameIsRejected) {
  EXPECT_EQ(yolo_import_error("head\n\nhand\n"), "classes.txt:2: empty class name (class 1)");
}

TEST(AnnotationsNumbers, YoloTrailingBlankClassLinesAreAccepted) {
  auto f = make("yolo");
  const std::string classes = timclr::read_file(f->dir / "classes.txt");
  timclr::write_file_atomic(f->dir / "classes.txt", classes + "\n \n\n");
  const auto r = an::import_yolo(f->options());
  EXPECT_TRUE(r.report.skipped.empty()) << r.report.summary();
  EXPECT_EQ(r.dataset.images.size(), 2u);
}

TEST(AnnotationsNumbers, CocoImageWidthBeyondIntIsOutOfRange) {
  auto f = make("coco");
  auto doc = coco_doc(*f);
  doc["images"][0]["width"] = 4294967297u;  // would wrap to 1
  EXPECT_TRUE(
      any_reason_contains(coco_import(*f, doc), "annotations.json: images[0].width: 4294967297 is out of range"));
}

TEST(AnnotationsNumbers, CocoImageIdBeyondLongIsOutOfRange) {
  auto f = make("coco");
  auto doc = coco_doc(*f);
  doc["images"][0]["id"] = 9223372036854775808u;
  EXPECT_TRUE(any_reason_contains(coco_import(*f, doc), "images[0].id: 9223372036854775808 is out of range"));
}

TEST(AnnotationsNumbers, CocoCategoryIdBeyondIntIsOutOfRange) {
  auto f = make("coco");
  auto doc = coco_doc(*f);
  doc["categories"][0]["id"] = 4294967296u + doc["categories"][0]["id"].get<std::uint64_t>();
  EXPECT_TRUE(any_reason_contains(coco_import(*f, doc), "annotations.json: categories[0].id: 42949672"));
}

TEST(AnnotationsNumbers, CocoAnnotationCategoryIdBeyondIntIsOutOfRange) {
  auto f = make("coco");
  auto doc = coco_doc(*f);
  doc["annotations"][0]["category_id"] = 4294967296u + doc["annotations"][0]["category_id"].get<std::uint64_t>();
  EXPECT_TRUE(any_reason_contains(coco_import(*f, doc), "annotations[0].category_id: 4294967"));
}

TEST(AnnotationsNumbers, CocoIscrowdMustBeZeroOrOne) {
  for (const nlohmann::json& value : {nlohmann::json(1e300), nlohmann::json(2), nlohmann::json(-1)}) {
    auto f = make("coco");
    auto doc = coco_doc(*f);
    doc["annotations"][0]["iscrowd"] = value;
    EXPECT_TRUE(any_reason_contains(coco_import(*f, doc), "annotations[0].iscrowd: ")) << value;
  }
}

namespace {

// Writes `value` after `key` in the fixture's `file` and expects the import to skip that file
// with "<file>:<line>: integer <value> is out of the 32-bit range".
void expect_out_of_range(const std::string& format, an::ImportResult (*import)(const an::ImportOptions&),
                         const std::string& file, const std::string& key, const std::string& value) {
  auto f = make(format);
  const long line = replace_value(f->dir / file, key, "\n", value);
  const auto r = import(f->options()).report;
  EXPECT_TRUE(
      any_reason_contains(r, file + ":" + std::to_string(line) + ": integer " + value + " is out of the 32-bit range"))
      << r.summary();
}

}  // namespace

TEST(AnnotationsNumbers, MaSizeBeyondIntNamesFileAndLine) {
  expect_out_of_range("ma", an::import_ma, "Annotations_RGB/seq1_000000.yml", "width: ", "4294967297");
}

TEST(AnnotationsNumbers, IodBoxCoordinateBeyondIntNamesFileAndLine) {
  expect_out_of_range("iod", an::import_iod, "Annotations/frame_000000.yml", "xmin: ", "-4294967000");
}
