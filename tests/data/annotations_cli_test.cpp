// The `timclr synth <detection format>` and `timclr labels ...` verbs end to end.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "libdata/core/files.hpp"
#include "support/test_support.hpp"

using timclr::test::exits_saying;
using timclr::test::run_timclr;
using timclr::test::ScratchDir;

namespace {

std::string q(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

}  // namespace

TEST(AnnotationsCli, ImportPrintsTheSummaryAndWritesTheDataset) {
  ScratchDir dir("ann-cli");
  ASSERT_EQ(run_timclr("synth iod --out " + q(dir / "iod") + " --images 6").status, 0);
  EXPECT_TRUE(
      exits_saying(run_timclr("labels import --format iod --root " + q(dir / "iod") + " --out " + q(dir / "d.json")), 0,
                   {"imported 6 images", "rescaled to 960x540"}));
  EXPECT_EQ(timclr::read_json(dir / "d.json")["images"].size(), 6u);
}

TEST(AnnotationsCli, ImportOfAnEmptyTreeFailsAndWritesNothing) {
  ScratchDir dir("ann-cli");
  std::filesystem::create_directories(dir / "empty/Annotations_RGB");
  const auto r = run_timclr("labels import --format ma --root " + q(dir / "empty") + " --out " + q(dir / "d.json"));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "d.json"));
}

TEST(AnnotationsCli, UnknownFormatIsAClearError) {
  ScratchDir dir("ann-cli");
  EXPECT_TRUE(
      exits_saying(run_timclr("labels import --format kitti --root " + q(dir.path()) + " --out " + q(dir / "d.json")),
                   1, {"unknown dataset format 'kitti' (known: ma, iod, voc, yolo, coco)"}));
}

TEST(AnnotationsCli, ExportFormatsComeFromTheExporterTable) {
  ScratchDir dir("ann-cli");
  EXPECT_TRUE(exits_saying(run_timclr("labels export " + q(dir / "d.json") + " --format kitti --out " + q(dir / "x")),
                           2, {"--format must be one of coco, yolo (not 'kitti')"}));
  EXPECT_TRUE(
      exits_saying(run_timclr("labels export --help"), 0, {"--format coco|yolo", "yolo: Ultralytics YOLO layout"}));
  EXPECT_TRUE(exits_saying(
      run_timclr("labels export " + q(dir / "d.json") + " --format yolo --no-images --out " + q(dir / "x")), 2,
      {"--no-images is for coco; the YOLO layout pairs labels/ with images/"}));
}

TEST(AnnotationsCli, RelabelSplitExportAndDrawChain) {
  ScratchDir dir("ann-cli");
  ASSERT_EQ(run_timclr("synth ma --out " + q(dir / "ma") + " --images 14 --seed 4").status, 0);
  ASSERT_EQ(run_timclr("labels import --format ma --root " + q(dir / "ma") + " --out " + q(dir / "a.json")).status, 0);
  auto r = run_timclr("labels relabel " + q(dir / "a.json") + " --preset ma-person --out " + q(dir / "b.json"));
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_TRUE(exits_saying(run_timclr("labels split " + q(dir / "b.json") +
                                      " --ratios train=0.65,test=0.35 --seed 1 --out " + q(dir / "c.json")),
                           0, {"train: "}));
  EXPECT_TRUE(exits_saying(run_timclr("labels stats " + q(dir / "c.json")), 0, {"TS2: 8 images"}));
  r = run_timclr("labels export " + q(dir / "c.json") + " --format coco --testset TS1 --out " + q(dir / "coco"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(timclr::read_json(dir / "coco/annotations.json")["images"].size(), 2u);
  r = run_timclr("labels export " + q(dir / "c.json") + " --format yolo --split train --out " + q(dir / "yolo"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "yolo/classes.txt"));
  r = run_timclr("labels draw " + q(dir / "c.json") + " --images 4 --out " + q(dir / "sheet.png"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_GT(std::filesystem::file_size(dir / "sheet.png"), 1000u);
}

TEST(AnnotationsCli, MergeJoinsTwoSources) {
  ScratchDir dir("ann-cli");
  ASSERT_EQ(run_timclr("synth voc --out " + q(dir / "voc") + " --images 3").status, 0);
  ASSERT_EQ(run_timclr("synth coco --out " + q(dir / "coco") + " --images 4").status, 0);
  ASSERT_EQ(run_timclr("labels import --format voc --root " + q(dir / "voc") + " --out " + q(dir / "v.json")).status,
            0);
  ASSERT_EQ(run_timclr("labels import --format coco --root " + q(dir / "coco") + " --out " + q(dir / "c.json")).status,
            0);
  const auto r =
      run_timclr("labels merge " + q(dir / "v.json") + " " + q(dir / "c.json") + " --out " + q(dir / "m.json"));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto m = timclr::read_json(dir / "m.json");
  EXPECT_EQ(m["images"].size(), 7u);
  EXPECT_EQ(m["categories"].size(), 6u);
}

TEST(AnnotationsCli, RelabelMapTakesAPresetNameUnlessAFileHasThatName) {
  ScratchDir dir("ann-cli");
  ASSERT_EQ(run_timclr("synth ma --out " + q(dir / "ma") + " --images 6").status, 0);
  ASSERT_EQ(run_timclr("labels import --format ma --root " + q(dir / "ma") + " --out " + q(dir / "a.json")).status, 0);
  ASSERT_TRUE(
      exits_saying(run_timclr("labels relabel " + q(dir / "a.json") + " --map ma-person --out " + q(dir / "b.json")), 0,
                   {"using the built-in preset"}));
  EXPECT_EQ(timclr::read_json(dir / "b.json")["categories"].size(), 1u);
  // A file named like the preset wins: this one maps every class to "someone".
  timclr::write_file_atomic(dir / "ma-person",
                            R"({"map": {"person": "someone", "pedestrian": "someone", "crutches": "someone",
                                        "walking_frame": "someone", "wheelchair": "someone",
                                        "push_wheelchair": "someone"}})");
  const auto r = timclr::test::run_command("cd " + q(dir.path()) + " && " + TIMCLR_BINARY +
                                           " labels relabel a.json --map ma-person --out c.json");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(timclr::read_json(dir / "c.json")["categories"][0]["name"], "someone");
}

TEST(AnnotationsCli, StatsNameAClassOnceAndDrawSaysWhenItHasFewerImages) {
  ScratchDir dir("ann-cli");
  ASSERT_EQ(run_timclr("synth ma --out " + q(dir / "ma") + " --images 5").status, 0);
  ASSERT_EQ(run_timclr("labels import --format ma --root " + q(dir / "ma") + " --out " + q(dir / "a.json")).status, 0);
  ASSERT_EQ(run_timclr("labels relabel " + q(dir / "a.json") + " --preset ma-person --out " + q(dir / "b.json")).status,
            0);
  auto r = run_timclr("labels stats " + q(dir / "b.json"));
  EXPECT_NE(r.output.find("\n  person: "), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("person (person)"), std::string::npos) << r.output;
  ASSERT_TRUE(
      exits_saying(run_timclr("labels draw " + q(dir / "b.json") + " --images 16 --out " + q(dir / "sheet.png")), 0,
                   {"all 5 images of the dataset (--images asked for 16)"}));
}
