// Sample ids, id lists and the standard NTU RGB+D splits, against hand-computed expectations.
#include <gtest/gtest.h>

#include "libdata/core/error.hpp"
#include "libdata/ntu/filter.hpp"

using namespace timclr;
using namespace timclr::ntu;

namespace {
SampleId id(const char* text) { return *SampleId::parse(text); }
}  // namespace

TEST(SampleId, ParsesAndPrintsTheFiveFields) {
  const auto s = SampleId::parse("S017C003P020R002A060");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->setup, 17);
  EXPECT_EQ(s->camera, 3);
  EXPECT_EQ(s->performer, 20);
  EXPECT_EQ(s->replication, 2);
  EXPECT_EQ(s->action, 60);
  EXPECT_EQ(s->str(), "S017C003P020R002A060");
  EXPECT_EQ(s->setup_camera(), "S017C003");
}

TEST(SampleId, RejectsAnythingElse) {
  for (const char* bad : {"", "S017C003P020R002A06", "S017C003P020R002A060_rgb", "X017C003P020R002A060",
                          "S017C003P020R002A0x0", "S000C003P020R002A060"})
    EXPECT_FALSE(SampleId::parse(bad)) << bad;
}

TEST(IdSet, ParsesListsAndRangesWithOrWithoutPrefix) {
  const auto s = IdSet::parse("A001-A060,A102", 'A');
  EXPECT_TRUE(s.contains(1));
  EXPECT_TRUE(s.contains(60));
  EXPECT_FALSE(s.contains(61));
  EXPECT_TRUE(s.contains(102));
  EXPECT_FALSE(s.contains(101));
  const auto t = IdSet::parse("1-3, 7", 'S');
  EXPECT_TRUE(t.contains(2));
  EXPECT_TRUE(t.contains(7));
  EXPECT_FALSE(t.contains(4));
  EXPECT_TRUE(IdSet{}.contains(12345));
}

TEST(IdSet, MalformedListsAreClearErrors) {
  EXPECT_THROW(IdSet::parse("A060-A001", 'A'), DataError);
  EXPECT_THROW(IdSet::parse("A00x", 'A'), DataError);
  EXPECT_THROW(IdSet::parse("1,,2", 'A'), DataError);
  try {
    IdSet::parse("B001", 'A');
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("B001"), std::string::npos);
  }
}

TEST(Splits, CrossSubjectFollowsThePublishedPerformerLists) {
  // NTU60 trains on 20 performers, NTU120 on 53 (which include NTU60's 20).
  EXPECT_EQ(cross_subject_training_performers(Benchmark::kNtu60).size(), 20u);
  EXPECT_EQ(cross_subject_training_performers(Benchmark::kNtu120).size(), 53u);
  EXPECT_TRUE(in_training_part(id("S001C001P001R001A001"), Split::kCrossSubject, Benchmark::kNtu60));
  EXPECT_FALSE(in_training_part(id("S001C001P003R001A001"), Split::kCrossSubject, Benchmark::kNtu60));
  EXPECT_TRUE(in_training_part(id("S001C001P038R001A001"), Split::kCrossSubject, Benchmark::kNtu60));
  EXPECT_FALSE(in_training_part(id("S001C001P040R001A001"), Split::kCrossSubject, Benchmark::kNtu60));
  EXPECT_FALSE(in_training_part(id("S020C001P045R001A001"), Split::kCrossSubject, Benchmark::kNtu60));
  EXPECT_TRUE(in_training_part(id("S020C001P045R001A001"), Split::kCrossSubject, Benchmark::kNtu120));
  EXPECT_FALSE(in_training_part(id("S020C001P106R001A001"), Split::kCrossSubject, Benchmark::kNtu120));
}

TEST(Splits, CrossViewTrainsOnCameras2And3) {
  EXPECT_FALSE(in_training_part(id("S001C001P001R001A001"), Split::kCrossView, Benchmark::kNtu60));
  EXPECT_TRUE(in_training_part(id("S001C002P001R001A001"), Split::kCrossView, Benchmark::kNtu60));
  EXPECT_TRUE(in_training_part(id("S001C003P001R001A001"), Split::kCrossView, Benchmark::kNtu60));
}

TEST(Splits, CrossSetupTrainsOnEvenSetupsAndExistsOnlyInNtu120) {
  EXPECT_TRUE(in_training_part(id("S002C001P001R001A001"), Split::kCrossSetup, Benchmark::kNtu120));
  EXPECT_FALSE(in_training_part(id("S031C001P001R001A001"), Split::kCrossSetup, Benchmark::kNtu120));
  SampleFilter f;
  f.split = Split::kCrossSetup;
  f.benchmark = Benchmark::kNtu60;
  EXPECT_THROW(f.validate(), DataError);
}

TEST(SampleFilter, CombinesRangesSplitAndPart) {
  SampleFilter f;
  f.actions = IdSet::parse("A001-A010", 'A');
  f.split = Split::kCrossView;
  f.part = Part::kTest;
  EXPECT_TRUE(f.accepts(id("S005C001P007R002A010")));
  EXPECT_FALSE(f.accepts(id("S005C002P007R002A010")));  // camera 2 is training
  EXPECT_FALSE(f.accepts(id("S005C001P007R002A011")));  // action outside the range
}

TEST(SampleFilter, Ntu60BenchmarkKeepsOnlyNtu60Samples) {
  SampleFilter f;
  f.benchmark = Benchmark::kNtu60;
  EXPECT_TRUE(f.accepts(id("S017C001P001R001A060")));
  EXPECT_FALSE(f.accepts(id("S018C001P001R001A001")));
  EXPECT_FALSE(f.accepts(id("S001C001P001R001A061")));
}
