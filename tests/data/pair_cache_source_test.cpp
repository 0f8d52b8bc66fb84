// The pair-cache sources (pipeline/pair_cache_source.hpp): what each hands the builder, that its
// loader owns what it reads from, and the conversion of a Δt in seconds.
#include "libdata/pipeline/pair_cache_source.hpp"

#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace fs = std::filesystem;
namespace pl = timclr::pipeline;
using timclr::test::data_error_of;
using timclr::test::run_timclr;
using timclr::test::ScratchDir;

namespace {

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

// The loader of `source`, called after the source (and everything it was made from) is gone.
std::vector<timclr::rgbd::RgbdFrame> load_after(pl::PairCacheSource source, std::vector<long> frames) {
  const auto entry = source.entries.front();
  const auto size = source.frame;
  const pl::FrameLoader load = source.load;
  source = {};
  return load(entry, frames, size);
}

}  // namespace

TEST(PairCacheSource, NtuHandsTheFilteredSamplesTheNominalRegistrationAndALoaderOfItsOwn) {
  ScratchDir dir("source-ntu");
  ASSERT_EQ(run_timclr("synth ntu --out " + quoted(dir / "root") + " --samples 3 --frames 12 --size 320x180").status,
            0);
  pl::NtuSourceOptions o;
  o.root = (dir / "root").string();
  o.threads = 1;
  pl::PairCacheSource all = pl::ntu_source(o, 64);
  ASSERT_EQ(all.entries.size(), 3u);
  EXPECT_EQ(all.frame, cv::Size(114, 64));
  EXPECT_EQ(all.filter, timclr::ntu::SampleFilter().describe());
  ASSERT_EQ(all.messages.size(), 1u);
  EXPECT_NE(all.messages[0].find("nominal Kinect v2 map"), std::string::npos);
  EXPECT_EQ(all.frame_rate, 0);
  const auto frames = load_after(all, {0, 11});
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[1].rgb.size(), cv::Size(114, 64));
  // The filter selects; the catalog's other samples are not handed on.
  const int action = all.entries[1].id.action;
  o.filter.actions = timclr::ntu::IdSet::parse(std::to_string(action), 'A');
  const auto chosen = pl::ntu_source(o, 64).entries;
  std::size_t expected = 0;
  for (const auto& e : all.entries) expected += e.id.action == action ? 1 : 0;
  EXPECT_EQ(chosen.size(), expected);
  for (const auto& e : chosen) EXPECT_EQ(e.id.action, action);
  // Without a catalog or a root there is nothing to index.
  EXPECT_NE(data_error_of([] { pl::ntu_source({}, 64); }).find("give --root"), std::string::npos);
}

TEST(PairCacheSource, SequencesConvertSecondsAtTheirMedianRateAndRefuseSecondsWithoutStamps) {
  ScratchDir dir("source-seq");
  ASSERT_EQ(
      run_timclr("synth sequences --out " + quoted(dir / "t") + " --layout tum --sequences 2 --frames 40 --size 64x48")
          .status,
      0);
  ASSERT_EQ(run_timclr("sequences index --root " + quoted(dir / "t") + " --layout tum --out " + quoted(dir / "t.json"))
                .status,
            0);
  const pl::PairCacheSource tum = pl::sequence_source((dir / "t.json").string(), 32);
  ASSERT_EQ(tum.entries.size(), 2u);
  EXPECT_EQ(tum.entries[0].usable_frames, 38);
  EXPECT_NEAR(tum.frame_rate, 28.46, 0.01);
  EXPECT_EQ(pl::delta_t_frames(tum, 0.5), 14);
  EXPECT_EQ(pl::delta_t_frames(tum, 1e-6), 1);  // at least one frame
  EXPECT_NE(data_error_of([&] { pl::delta_t_frames(tum, 0); }).find("must be positive"), std::string::npos);
  const auto frames = load_after(tum, {0, 14});
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].depth.size(), frames[0].rgb.size());

  ASSERT_EQ(run_timclr("synth sequences --out " + quoted(dir / "f") + " --sequences 1 --frames 20 --size 64x36").status,
            0);
  ASSERT_EQ(run_timclr("sequences index --root " + quoted(dir / "f") + " --registered --out " + quoted(dir / "f.json"))
                .status,
            0);
  const pl::PairCacheSource plain = pl::sequence_source((dir / "f.json").string(), 32);
  const std::string e = data_error_of([&] { pl::delta_t_frames(plain, 0.5); });
  EXPECT_NE(e.find((dir / "f.json").string()), std::string::npos) << e;
  EXPECT_NE(e.find("frames layout"), std::string::npos) << e;
}
