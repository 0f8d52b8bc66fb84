// The unified record: JSON layout, validation with JSON paths, atomic writes.
#include <gtest/gtest.h>

#include <limits>

#include <nlohmann/json.hpp>

#include "libdata/annotations/dataset.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "support/test_support.hpp"

namespace an = timclr::annotations;
using nlohmann::json;
using timclr::test::ScratchDir;

namespace {

an::Dataset small_dataset() {
  an::Dataset d;
  d.name = "small";
  d.categories = {{1, "person", "person", {}}, {2, "head", "body-part", {}}};
  an::Image im;
  im.id = 1;
  im.rgb = "rgb/a.png";
  im.depth = "depth/a.png";
  im.width = 640;
  im.height = 480;
  im.group = "seq1";
  im.tags = {"testset:TS1"};
  d.images = {im};
  an::Annotation a;
  a.id = 1, a.image_id = 1, a.category_id = 1, a.x = 10, a.y = 20, a.w = 100, a.h = 200, a.depth_m = 2.5;
  a.source_file = "ann/a.yml", a.source_line = 9;
  d.annotations = {a};
  return d;
}

std::string error_of(const json& j) {
  try {
    an::from_json(j, "dataset.json");
  } catch (const timclr::DataError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(AnnotationsDataset, JsonRoundTripKeepsEveryField) {
  const an::Dataset d = small_dataset();
  const an::Dataset back = an::from_json(an::to_json(d));
  EXPECT_EQ(an::to_json(back), an::to_json(d));
  ASSERT_EQ(back.annotations.size(), 1u);
  EXPECT_EQ(*back.annotations[0].depth_m, 2.5);
  EXPECT_EQ(back.annotations[0].source_line, 9);
  EXPECT_EQ(back.images[0].tags, std::vector<std::string>{"testset:TS1"});
}

TEST(AnnotationsDataset, FormatVersionIsWrittenAndChecked) {
  json j = an::to_json(small_dataset());
  EXPECT_EQ(j["format_version"], an::kFormatVersion);
  j["format_version"] = 99;
  EXPECT_NE(error_of(j).find("dataset.json: format_version: 99 is not supported"), std::string::npos) << error_of(j);
}

TEST(AnnotationsDataset, ZeroWidthBoxErrorNamesTheJsonPath) {
  an::Dataset d = small_dataset();
  d.annotations.push_back(d.annotations[0]);
  d.annotations[1].id = 2;
  d.annotations[1].w = 0;
  EXPECT_EQ(error_of(an::to_json(d)), "dataset.json: annotations[1].bbox: width must be > 0");
}

TEST(AnnotationsDataset, DuplicateAnnotationIdsAreRejected) {
  an::Dataset d = small_dataset();
  d.annotations.push_back(d.annotations[0]);
  EXPECT_NE(error_of(an::to_json(d)).find("annotations[1].id: duplicate annotation id 1"), std::string::npos);
}

TEST(AnnotationsDataset, AnnotationIdZeroIsRejected) {
  an::Dataset d = small_dataset();
  d.annotations[0].id = 0;
  EXPECT_NE(error_of(an::to_json(d)).find("annotations[0].id: must be >= 1"), std::string::npos);
}

TEST(AnnotationsDataset, ReferenceToMissingImageIsRejected) {
  an::Dataset d = small_dataset();
  d.annotations[0].image_id = 7;
  EXPECT_NE(error_of(an::to_json(d)).find("annotations[0].image_id: no image with id 7"), std::string::npos);
}

TEST(AnnotationsDataset, PathEscapingTheRootIsRejected) {
  an::Dataset d = small_dataset();
  d.images[0].rgb = "../outside.png";
  EXPECT_NE(error_of(an::to_json(d)).find("images[0].rgb"), std::string::npos);
  d.images[0].rgb = "/etc/passwd";
  EXPECT_NE(error_of(an::to_json(d)).find("images[0].rgb"), std::string::npos);
}

TEST(AnnotationsDataset, WrongTypeNamesTheKey) {
  json j = an::to_json(small_dataset());
  j["images"][0]["width"] = "640";
  EXPECT_EQ(error_of(j), "dataset.json: images[0].width: must be an integer");
}

TEST(AnnotationsDataset, BoxOutsideItsImageIsRejected) {
  an::Dataset d = small_dataset();
  d.annotations[0].x = 600;
  EXPECT_NE(error_of(an::to_json(d)).find("annotations[0].bbox: box lies outside its 640x480 image"),
            std::string::npos);
}

TEST(AnnotationsDataset, UnknownSupercategoryIsRejected) {
  an::Dataset d = small_dataset();
  d.categories[0].supercategory = "animal";
  EXPECT_NE(error_of(an::to_json(d)).find("categories[0].supercategory"), std::string::npos);
}

TEST(AnnotationsDataset, WriteThenReadResolvesTheRootRelativeToTheFile) {
  ScratchDir dir("ann-ds");
  an::Dataset d = small_dataset();
  d.root = dir.path() / "tree";
  an::write_dataset(dir / "out/dataset.json", d);
  EXPECT_EQ(timclr::read_json(dir / "out/dataset.json")["root"], "../tree");
  const an::Dataset back = an::read_dataset(dir / "out/dataset.json");
  EXPECT_EQ(back.root, (dir.path() / "tree").lexically_normal());
}

TEST(AnnotationsDataset, InvalidDatasetIsNotWritten) {
  ScratchDir dir("ann-ds");
  an::Dataset d = small_dataset();
  d.annotations[0].h = -3;
  EXPECT_THROW(an::write_dataset(dir / "dataset.json", d), timclr::DataError);
  EXPECT_FALSE(std::filesystem::exists(dir / "dataset.json"));
}

TEST(AnnotationsDataset, SchemaFileIsDraft202012AndVersioned) {
  const json schema = timclr::read_json(std::string(TIMCLR_SOURCE_DIR) + "/schemas/detection-dataset.schema.json");
  EXPECT_EQ(schema["$schema"], "https://json-schema.org/draft/2020-12/schema");
  EXPECT_EQ(schema["properties"]["format_version"]["const"], an::kFormatVersion);
  // Every key the writer emits is declared by the schema (additionalProperties is false).
  const json j = an::to_json(small_dataset());
  for (const auto& [k, v] : j.items()) EXPECT_TRUE(schema["properties"].contains(k)) << k;
  for (const auto& [k, v] : j["images"][0].items())
    EXPECT_TRUE(schema["properties"]["images"]["items"]["properties"].contains(k)) << k;
  for (const auto& [k, v] : j["annotations"][0].items())
    EXPECT_TRUE(schema["properties"]["annotations"]["items"]["properties"].contains(k)) << k;
}

TEST(AnnotationsDataset, IntegersBeyond32BitsAreRejectedNotWrapped) {
  json j = an::to_json(small_dataset());
  j["images"][0]["width"] = 4294967297LL;  // would wrap to 1
  EXPECT_EQ(error_of(j), "dataset.json: images[0].width: 4294967297 is out of range for a 32-bit integer");
  j = an::to_json(small_dataset());
  j["annotations"][0]["category_id"] = -4294967295LL;
  EXPECT_NE(error_of(j).find("annotations[0].category_id"), std::string::npos) << error_of(j);
  // JSON's unsigned integers past int64: 2^64 - 1 was read as -1, an int-sized id that passed.
  j = an::to_json(small_dataset());
  j["annotations"][0]["category_id"] = std::numeric_limits<std::uint64_t>::max();
  EXPECT_EQ(error_of(j),
            "dataset.json: annotations[0].category_id: 18446744073709551615 is out of range for a 64-bit integer");
}

TEST(AnnotationsDataset, AddImageGivesSequentialIdsAndPointsBoxesAtTheImage) {
  an::Dataset d;
  an::Image first;
  first.id = 40;  // an id given by a source is replaced
  an::Annotation box;
  box.id = 7, box.image_id = 99;
  EXPECT_EQ(d.add_image(first, {box, box}), 1);
  EXPECT_EQ(d.add_image(an::Image{}, {box}), 2);
  ASSERT_EQ(d.images.size(), 2u);
  EXPECT_EQ(d.images[0].id, 1);
  EXPECT_EQ(d.images[1].id, 2);
  ASSERT_EQ(d.annotations.size(), 3u);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(d.annotations[k].id, k + 1);
  EXPECT_EQ(d.annotations[0].image_id, 1);
  EXPECT_EQ(d.annotations[1].image_id, 1);
  EXPECT_EQ(d.annotations[2].image_id, 2);
}

TEST(AnnotationsDataset, AddAnnotationKeepsItsImage) {
  an::Dataset d;
  d.add_image(an::Image{});
  an::Annotation box;
  box.image_id = 1;
  EXPECT_EQ(d.add_annotation(box), 1);
  EXPECT_EQ(d.add_annotation(box), 2);
  EXPECT_EQ(d.annotations[1].image_id, 1);
}
