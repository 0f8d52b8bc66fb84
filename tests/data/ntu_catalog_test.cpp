// The catalog of a synthetic root: frame counts, usable ranges, every planted defect, incremental re-indexing.
#include <gtest/gtest.h>

#include <thread>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/ntu/indexer.hpp"
#include "support/ntu_fixture.hpp"
#include "support/test_support.hpp"

namespace fs = std::filesystem;
using namespace timclr;

namespace {

ntu::Catalog index_fixture(const fs::path& root, ntu::CountBy by = ntu::CountBy::kPackets) {
  ntu::IndexOptions o;
  o.root = root;
  o.count_by = by;
  o.missing_skeletons = root / "NTU_RGBD120_samples_with_missing_skeletons.txt";
  return ntu::index_catalog(o);
}

// The sample that the generator planted `planted` in.
const ntu::CatalogEntry& planted_in(const ntu::Catalog& c, const fs::path& root, const std::string& planted) {
  const auto truth = read_json(root / "synth_truth.json");
  for (const auto& s : truth["samples"])
    for (const auto& d : s["defects"])
      if (d == planted) return *c.find(s["id"].get<std::string>());
  throw std::runtime_error("not planted: " + planted);
}

}  // namespace

TEST(NtuCatalog, CleanSampleHasAllCountsAndNoDefect) {
  const fs::path root = test::ntu_fixture(test::small_ntu_options());
  const auto c = index_fixture(root);
  ASSERT_EQ(c.samples.size(), 8u);
  const auto& e = c.samples.front();  // sample order is by id; find the clean one through the truth file
  const auto truth = read_json(root / "synth_truth.json")["samples"][0];
  const auto* clean = c.find(truth["id"]);
  ASSERT_NE(clean, nullptr);
  EXPECT_TRUE(clean->defects.empty()) << clean->defects.front();
  EXPECT_EQ(clean->rgb_frames, 60);
  EXPECT_EQ(clean->depth_frames, 60);
  EXPECT_EQ(clean->skeleton_frames, 60);
  EXPECT_EQ(clean->usable_frames, 60);
  EXPECT_EQ(clean->depth_frame_path(0),
            "nturgb+d_depth_masked/" + truth["id"].get<std::string>() + "/MDepth-00000001.png");
  EXPECT_LE(e.id.str(), clean->id.str());
}

TEST(NtuCatalog, EveryPlantedDefectIsListed) {
  const fs::path root = test::ntu_fixture(test::small_ntu_options());
  const auto c = index_fixture(root);
  using namespace ntu::defect;
  EXPECT_TRUE(planted_in(c, root, "missing-skeleton").has_defect(kMissingSkeleton));
  EXPECT_TRUE(planted_in(c, root, "missing-skeleton").has_defect(kListedMissingSkeleton));
  EXPECT_TRUE(planted_in(c, root, "empty-skeleton-frames").has_defect(kEmptySkeletonFrames));
  EXPECT_TRUE(planted_in(c, root, "more-than-2-bodies").has_defect(kManyBodies));
  const auto& mismatch = planted_in(c, root, "frame-count-mismatch");
  EXPECT_TRUE(mismatch.has_defect(kFrameCountMismatch));
  EXPECT_EQ(mismatch.usable_frames, 56);  // the smallest count (depth)
  const auto& truncated = planted_in(c, root, "truncated-video");
  EXPECT_TRUE(truncated.has_defect(kFrameCountMismatch));
  EXPECT_LT(truncated.usable_frames, 60);
  const auto& garbage = planted_in(c, root, "unreadable-video");
  EXPECT_TRUE(garbage.has_defect(kUnreadableRgb));
  EXPECT_FALSE(garbage.usable());
  const auto& gap = planted_in(c, root, "missing-depth-frame");
  EXPECT_TRUE(gap.has_defect(kDepthGap));
  EXPECT_EQ(gap.usable_frames, 30);  // frames before the gap
}

TEST(NtuCatalog, CountingByDecodingAgreesWithPacketsOnIntactVideos) {
  const fs::path root = test::ntu_fixture(test::small_ntu_options());
  const auto by_packets = index_fixture(root);
  const auto by_decode = index_fixture(root, ntu::CountBy::kDecode);
  for (std::size_t i = 0; i < by_packets.samples.size(); ++i) {
    if (by_packets.samples[i].has_defect(ntu::defect::kUnreadableRgb)) continue;
    EXPECT_EQ(by_packets.samples[i].rgb_frames, by_decode.samples[i].rgb_frames) << by_packets.samples[i].id.str();
  }
}

TEST(NtuCatalog, JsonRoundTripKeepsEverything) {
  const auto c = index_fixture(test::ntu_fixture(test::small_ntu_options()));
  const auto back = ntu::Catalog::from_json(c.to_json());
  EXPECT_EQ(back.to_json(), c.to_json());
}

TEST(NtuCatalog, ReindexReusesUnchangedEntriesAndRedoesChangedOnes) {
  test::ScratchDir scratch("catalog-incremental");
  const fs::path root = scratch / "ntu";
  fs::copy(test::ntu_fixture(test::small_ntu_options(true)), root, fs::copy_options::recursive);
  ntu::IndexOptions o;
  o.root = root;
  const auto first = ntu::index_catalog(o);
  o.previous = &first;
  ntu::IndexStats stats;
  auto second = ntu::index_catalog(o, &stats);
  EXPECT_EQ(stats.reused, 8u);
  EXPECT_EQ(second.to_json(), first.to_json());
  // Remove the last depth frame of one sample: only that entry is indexed again.
  const auto& victim = first.samples[3];
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  fs::remove(root / victim.depth_frame_path(59));
  second = ntu::index_catalog(o, &stats);
  EXPECT_EQ(stats.reused, 7u);
  EXPECT_EQ(second.find(victim.id.str())->depth_frames, 59);
  EXPECT_TRUE(second.find(victim.id.str())->has_defect(ntu::defect::kFrameCountMismatch));
}

TEST(NtuCatalog, FiltersSelectSamples) {
  ntu::IndexOptions o;
  o.root = test::ntu_fixture(test::small_ntu_options());
  o.filter.cameras = ntu::IdSet::parse("C001", 'C');
  const auto c = ntu::index_catalog(o);
  EXPECT_FALSE(c.samples.empty());
  for (const auto& e : c.samples) EXPECT_EQ(e.id.camera, 1);
}

TEST(NtuCatalog, NotAReleaseRootIsAClearError) {
  test::ScratchDir scratch("catalog-empty");
  ntu::IndexOptions o;
  o.root = scratch.path();
  try {
    ntu::index_catalog(o);
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("not an NTU RGB+D root"), std::string::npos);
  }
}

TEST(NtuCatalog, CliPrintsTheDefectTable) {
  test::ScratchDir scratch("catalog-cli");
  const fs::path root = test::ntu_fixture(test::small_ntu_options());
  const auto r =
      test::run_timclr("ntu index --root " + root.string() + " --out " + (scratch / "c.json").string() +
                       " --missing-skeletons " + (root / "NTU_RGBD120_samples_with_missing_skeletons.txt").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("unreadable-rgb"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("8 samples, 7 usable"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(scratch / "c.json"));
}

TEST(NtuCatalog, CliReadsTheOfficialMissingSkeletonListFromTheRootAndSaysSo) {
  test::ScratchDir scratch("catalog-cli");
  const fs::path root = test::ntu_fixture(test::small_ntu_options());
  const auto r = test::run_timclr("ntu index --root " + root.string() + " --out " + (scratch / "c.json").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("using the official missing-skeleton list " +
                          (root / "NTU_RGBD120_samples_with_missing_skeletons.txt").string()),
            std::string::npos)
      << r.output;
  const auto c = ntu::Catalog::from_json(read_json(scratch / "c.json"));
  EXPECT_TRUE(planted_in(c, root, "missing-skeleton").has_defect(ntu::defect::kListedMissingSkeleton));
}

TEST(NtuCatalog, CliWithoutAListInTheRootMarksNoSampleAsListed) {
  test::ScratchDir scratch("catalog-cli");
  const fs::path root = test::ntu_fixture(test::small_ntu_options());
  const fs::path copy = scratch / "root";
  fs::copy(root, copy, fs::copy_options::recursive);
  fs::remove(copy / "NTU_RGBD120_samples_with_missing_skeletons.txt");
  const auto r = test::run_timclr("ntu index --root " + copy.string() + " --out " + (scratch / "c.json").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output.find("official missing-skeleton list"), std::string::npos) << r.output;
  const auto c = ntu::Catalog::from_json(read_json(scratch / "c.json"));
  EXPECT_FALSE(planted_in(c, copy, "missing-skeleton").has_defect(ntu::defect::kListedMissingSkeleton));
}

TEST(NtuCatalog, ASequenceCatalogGivenAsAnNtuCatalogNamesTheFlagItBelongsTo) {
  const std::string e = test::data_error_of([] {
    ntu::Catalog::from_json(
        nlohmann::json{{"format", "timclr-sequences"}, {"version", 1}, {"sequences", nlohmann::json::array()}});
  });
  EXPECT_NE(e.find("sequence catalog"), std::string::npos) << e;
  EXPECT_NE(e.find("pairs build --sequences"), std::string::npos) << e;
  const std::string other = test::data_error_of([] { ntu::Catalog::from_json(nlohmann::json{{"format", "x"}}); });
  EXPECT_NE(other.find("--sequences"), std::string::npos) << other;
  test::ScratchDir scratch("catalog-kind");
  write_file_atomic(scratch / "seqs.json", R"({"format": "timclr-sequences", "version": 1, "sequences": []})");
  const auto r = test::run_timclr("pairs build --root " + scratch.path().string() + " --catalog " +
                                  (scratch / "seqs.json").string() + " --out " + (scratch / "cache").string());
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("pairs build --sequences"), std::string::npos) << r.output;
}
