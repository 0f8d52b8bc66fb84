// The pair-cache builder on synthetic in-memory samples (through the FrameLoader seam): content,
// thread independence, resume, refusals, defects, workers + merge.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <fstream>

#include "libdata/augment/view_transform.hpp"
#include "libdata/batches/pair_batch_iterator.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/progress_sink.hpp"
#include "libdata/pipeline/pair_cache_builder.hpp"
#include "libdata/pipeline/pair_cache_merge.hpp"
#include "libdata/shards/h5.hpp"
#include "libdata/shards/shard_reader.hpp"
#include "support/pair_cache_fixture.hpp"
#include "support/test_support.hpp"

using namespace timclr;
using namespace timclr::pipeline;
namespace fs = std::filesystem;

namespace {

// Empty when the cache verifies, else the first problem (so a failure says why).
std::string verify_problem(const fs::path& dir) {
  const auto report = shards::verify_cache(dir);
  return report.ok() ? std::string() : report.problems.front();
}

bool same_pairs(const fs::path& a, const fs::path& b) {
  shards::ShardReader ra(a), rb(b);
  if (ra.size() != rb.size()) return false;
  for (std::size_t i = 0; i < ra.size(); ++i) {
    const auto pa = ra.read(i), pb = rb.read(i);
    if (pa.meta.sample != pb.meta.sample || pa.meta.t1 != pb.meta.t1 || pa.meta.t2 != pb.meta.t2) return false;
    for (int k = 0; k < 2; ++k)
      if (cv::norm(pa.rgb[k], pb.rgb[k], cv::NORM_INF) != 0 || cv::norm(pa.depth[k], pb.depth[k], cv::NORM_INF) != 0)
        return false;
  }
  return true;
}

// A kill's victim and its reference: the same 5-video cache built into dir/c and dir/clean.
void build_clean_and_victim(const test::ScratchDir& dir) {
  build_pair_cache(test::catalog_entries(5), test::small_cache_options(dir / "clean"), test::encoded_frames);
  build_pair_cache(test::catalog_entries(5), test::small_cache_options(dir / "c"), test::encoded_frames);
}

// Reruns the victim's build, which keeps `kept` and writes `written` shards, and checks that
// dir/c then equals dir/clean: shard digests, manifest bytes, verification.
void expect_rerun_restores(const test::ScratchDir& dir, int kept, int written) {
  const auto report =
      build_pair_cache(test::catalog_entries(5), test::small_cache_options(dir / "c"), test::encoded_frames);
  EXPECT_EQ(report.kept_shards, kept);
  EXPECT_EQ(report.written_shards, written);
  EXPECT_EQ(test::cache_digests(dir / "c"), test::cache_digests(dir / "clean"));
  EXPECT_EQ(read_file(dir / "c" / "manifest.json"), read_file(dir / "clean" / "manifest.json"));
  EXPECT_EQ(verify_problem(dir / "c"), "");
}

}  // namespace

TEST(PairCacheBuilder, WritesEveryPlannedPairWithItsFrames) {
  test::ScratchDir dir("build");
  const auto report =
      build_pair_cache(test::catalog_entries(5), test::small_cache_options(dir / "c"), test::encoded_frames);
  EXPECT_EQ(report.planned, 15);
  EXPECT_EQ(report.pairs, 15);
  EXPECT_EQ(report.written_shards, 4);  // 4 + 4 + 4 + 3
  shards::ShardReader reader(dir / "c");
  ASSERT_EQ(reader.size(), 15u);
  for (std::size_t i = 0; i < reader.size(); ++i) {
    const auto p = reader.read(i);
    EXPECT_EQ(p.meta.t2 - p.meta.t1, 20);
    EXPECT_EQ(p.rgb[0].at<cv::Vec3b>(0, 0)[0], p.meta.t1);
    EXPECT_EQ(p.depth[1].at<std::uint16_t>(3, 3), 1000 + 10 * p.meta.t2 + p.meta.performer);
  }
  EXPECT_EQ(verify_problem(dir / "c"), "");
}

TEST(PairCacheBuilder, ThreadCountDoesNotChangeTheShards) {
  test::ScratchDir dir("build");
  auto one = test::small_cache_options(dir / "one"), four = test::small_cache_options(dir / "four");
  one.threads = 1;
  four.threads = 4;
  build_pair_cache(test::catalog_entries(6), one, test::encoded_frames);
  build_pair_cache(test::catalog_entries(6), four, test::encoded_frames);
  EXPECT_EQ(test::cache_digests(dir / "one"), test::cache_digests(dir / "four"));
}

TEST(PairCacheBuilder, DefectiveSampleIsRecordedAndSkipped) {
  test::ScratchDir dir("build");
  const auto all = test::catalog_entries(5);
  const std::string bad = all[2].id.str();
  auto loader = [&](const ntu::CatalogEntry& e, const std::vector<long>& f, cv::Size s) {
    if (e.id.str() == bad) fail(Where::in_sample(bad, f[0]), "cannot decode");
    return test::encoded_frames(e, f, s);
  };
  const auto report = build_pair_cache(all, test::small_cache_options(dir / "c"), loader);
  EXPECT_EQ(report.pairs, 12);
  const auto m = shards::Manifest::load(dir / "c");
  ASSERT_EQ(m.defects.size(), 1u);
  EXPECT_EQ(m.defects[0].sample, bad);
  EXPECT_EQ(m.defects[0].stage, "load");
  EXPECT_EQ(m.defects[0].pairs_lost, 3);
  EXPECT_NE(m.defects[0].reason.find("cannot decode"), std::string::npos);
  EXPECT_EQ(verify_problem(dir / "c"), "");
}

TEST(PairCacheBuilder, ABugInTheLoaderStopsTheBuildInsteadOfBecomingADefect) {
  test::ScratchDir dir("build");
  const auto all = test::catalog_entries(5);
  const std::string bad = all[2].id.str();
  auto loader = [&](const ntu::CatalogEntry& e, const std::vector<long>& f, cv::Size s) {
    if (e.id.str() == bad) throw std::logic_error("loader bug");  // not a DataError: a programming error
    return test::encoded_frames(e, f, s);
  };
  EXPECT_THROW(build_pair_cache(all, test::small_cache_options(dir / "c"), loader), std::logic_error);
  // Nothing recorded the bug as a defective sample, and the cache is not complete.
  if (fs::exists(dir / "c/manifest.json")) {
    const auto m = shards::Manifest::load(dir / "c");
    EXPECT_FALSE(m.complete);
    for (const auto& d : m.defects) EXPECT_NE(d.sample, bad) << d.reason;
  }
}

// Records what a job reports, to check the builder reports through its sink alone.
class RecordingSink : public ProgressSink {
 public:
  void begin(const std::string& label, std::size_t total, const std::string& unit) override {
    events.push_back("begin " + label + " " + std::to_string(total) + " " + unit);
  }
  void advance(std::size_t n) override { done += n; }
  void finish() override { events.push_back("finish"); }
  std::vector<std::string> events;
  std::atomic<std::size_t> done{0};
};

TEST(PairCacheBuilder, ReportsProgressThroughItsSinkAndPrintsNothingItself) {
  test::ScratchDir dir("build");
  RecordingSink sink;
  auto o = test::small_cache_options(dir / "c");
  o.progress = &sink;
  testing::internal::CaptureStderr();
  build_pair_cache(test::catalog_entries(4), o, test::encoded_frames);
  o.out = dir / "silent";
  o.progress = nullptr;
  build_pair_cache(test::catalog_entries(4), o, test::encoded_frames);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(sink.events, (std::vector<std::string>{"begin pairs build 12 pairs", "finish"}));
  EXPECT_EQ(sink.done, 12u);
}

TEST(PairCacheBuilder, ShortSampleIsAPlanDefect) {
  test::ScratchDir dir("build");
  auto all = test::catalog_entries(3);
  all[1].usable_frames = 10;
  build_pair_cache(all, test::small_cache_options(dir / "c"), test::encoded_frames);
  const auto m = shards::Manifest::load(dir / "c");
  ASSERT_EQ(m.defects.size(), 1u);
  EXPECT_EQ(m.defects[0].stage, "plan");
  EXPECT_EQ(m.pairs(), 6);
}

TEST(PairCacheBuilder, ResumeAfterACrashGivesTheSameShards) {
  test::ScratchDir dir("build");
  build_pair_cache(test::catalog_entries(6), test::small_cache_options(dir / "clean"), test::encoded_frames);
  // Interrupt a build mid-shard: the hook throws like a crash would stop the writer.
  auto crashing = test::small_cache_options(dir / "c");
  crashing.after_pair = [](std::int64_t n) {
    if (n == 10) throw std::runtime_error("simulated crash");
  };
  EXPECT_THROW(build_pair_cache(test::catalog_entries(6), crashing, test::encoded_frames), std::runtime_error);
  EXPECT_EQ(shards::Manifest::load(dir / "c").shards.size(), 2u);
  std::ofstream(dir / "c" / "shard-00002.h5.partial-999") << "left by a killed process";
  int loads = 0;
  auto counting = [&](const ntu::CatalogEntry& e, const std::vector<long>& f, cv::Size s) {
    ++loads;
    return test::encoded_frames(e, f, s);
  };
  const auto report = build_pair_cache(test::catalog_entries(6), test::small_cache_options(dir / "c"), counting);
  EXPECT_EQ(report.kept_shards, 2);
  EXPECT_LT(loads, 6);  // samples wholly inside the kept shards are not decoded again
  EXPECT_EQ(test::cache_digests(dir / "c"), test::cache_digests(dir / "clean"));
  EXPECT_FALSE(fs::exists(dir / "c" / "shard-00002.h5.partial-999"));
  EXPECT_EQ(read_file(dir / "c" / "manifest.json"), read_file(dir / "clean" / "manifest.json"));
}

TEST(PairCacheBuilder, RerunOfACompleteCacheDecodesNothing) {
  test::ScratchDir dir("build");
  build_pair_cache(test::catalog_entries(4), test::small_cache_options(dir / "c"), test::encoded_frames);
  int loads = 0;
  auto counting = [&](const ntu::CatalogEntry& e, const std::vector<long>& f, cv::Size s) {
    ++loads;
    return test::encoded_frames(e, f, s);
  };
  const auto report = build_pair_cache(test::catalog_entries(4), test::small_cache_options(dir / "c"), counting);
  EXPECT_EQ(loads, 0);
  EXPECT_EQ(report.written_shards, 0);
  EXPECT_EQ(report.pairs, 12);
}

TEST(PairCacheBuilder, CorruptKeptShardIsRedone) {
  test::ScratchDir dir("build");
  build_pair_cache(test::catalog_entries(4), test::small_cache_options(dir / "c"), test::encoded_frames);
  const auto before = test::cache_digests(dir / "c");
  std::ofstream(dir / "c" / "shard-00001.h5", std::ios::binary | std::ios::trunc) << "damaged";
  const auto report =
      build_pair_cache(test::catalog_entries(4), test::small_cache_options(dir / "c"), test::encoded_frames);
  EXPECT_EQ(report.kept_shards, 1);
  EXPECT_EQ(test::cache_digests(dir / "c"), before);
}

TEST(PairCacheBuilder, OtherParametersAreRefusedUnlessOverwrite) {
  test::ScratchDir dir("build");
  build_pair_cache(test::catalog_entries(3), test::small_cache_options(dir / "c"), test::encoded_frames);
  auto other = test::small_cache_options(dir / "c");
  other.plan.delta_t = 10;
  try {
    build_pair_cache(test::catalog_entries(3), other, test::encoded_frames);
    FAIL() << "no refusal";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("delta_t"), std::string::npos) << e.what();
  }
  other.overwrite = true;
  build_pair_cache(test::catalog_entries(3), other, test::encoded_frames);
  EXPECT_EQ(shards::Manifest::load(dir / "c").parameters.plan.delta_t, 10);
}

TEST(PairCacheBuilder, ChangedCatalogIsRefused) {
  test::ScratchDir dir("build");
  build_pair_cache(test::catalog_entries(3), test::small_cache_options(dir / "c"), test::encoded_frames);
  EXPECT_THROW(build_pair_cache(test::catalog_entries(4), test::small_cache_options(dir / "c"), test::encoded_frames),
               DataError);
}

TEST(PairCacheBuilder, ForeignDirectoryIsRefused) {
  test::ScratchDir dir("build");
  std::ofstream(dir / "notes.txt") << "mine";
  EXPECT_THROW(build_pair_cache(test::catalog_entries(2), test::small_cache_options(dir.path()), test::encoded_frames),
               DataError);
}

TEST(PairCacheBuilder, BadSizeIsAClearError) {
  test::ScratchDir dir("build");
  auto o = test::small_cache_options(dir / "c");
  o.width = 23;
  EXPECT_THROW(build_pair_cache(test::catalog_entries(2), o, test::encoded_frames), DataError);
}

TEST(PairCacheMerge, ThreeWorkersEqualOneWorkerPairForPair) {
  test::ScratchDir dir("build");
  auto all = test::catalog_entries(7);
  const std::string bad = all[4].id.str();
  auto loader = [&](const ntu::CatalogEntry& e, const std::vector<long>& f, cv::Size s) {
    if (e.id.str() == bad) fail(Where::in_sample(bad), "broken");
    return test::encoded_frames(e, f, s);
  };
  build_pair_cache(all, test::small_cache_options(dir / "one"), loader);
  std::vector<fs::path> parts;
  for (int w = 0; w < 3; ++w) {
    auto o = test::small_cache_options(dir / ("w" + std::to_string(w)));
    o.worker = w;
    o.workers = 3;
    build_pair_cache(all, o, loader);
    parts.push_back(o.out);
  }
  std::swap(parts[0], parts[2]);  // merge does not depend on argument order
  const auto merged = merge_pair_caches(parts, dir / "merged");
  EXPECT_EQ(merged.defects.size(), 1u);
  EXPECT_EQ(verify_problem(dir / "merged"), "");
  EXPECT_TRUE(same_pairs(dir / "one", dir / "merged"));
}

TEST(PairCacheMerge, MissingWorkerIsRefused) {
  test::ScratchDir dir("build");
  std::vector<fs::path> parts;
  for (int w = 0; w < 3; w += 2) {
    auto o = test::small_cache_options(dir / ("w" + std::to_string(w)));
    o.worker = w;
    o.workers = 3;
    build_pair_cache(test::catalog_entries(6), o, test::encoded_frames);
    parts.push_back(o.out);
  }
  EXPECT_THROW(merge_pair_caches(parts, dir / "merged"), DataError);
}

TEST(PairCacheMerge, DifferentParametersAreRefused) {
  test::ScratchDir dir("build");
  auto a = test::small_cache_options(dir / "a"), b = test::small_cache_options(dir / "b");
  a.workers = b.workers = 2;
  b.worker = 1;
  b.plan.seed = 5;
  build_pair_cache(test::catalog_entries(4), a, test::encoded_frames);
  build_pair_cache(test::catalog_entries(4), b, test::encoded_frames);
  try {
    merge_pair_caches({a.out, b.out}, dir / "merged");
    FAIL() << "no refusal";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("seed"), std::string::npos) << e.what();
  }
}

TEST(PairCacheBuilder, MaterialisedViewsAreTheAugmentOfTheStoredPair) {
  test::ScratchDir dir("build");
  auto o = test::small_cache_options(dir / "c");
  o.height = 64;
  o.width = 96;
  o.views = 2;
  o.shard_pairs = 100;
  build_pair_cache(test::catalog_entries(2), o, test::encoded_frames);
  EXPECT_EQ(verify_problem(dir / "c"), "");
  shards::ShardReader reader(dir / "c");
  const auto pair = reader.read(1);
  const auto config = augment::AugmentConfig::for_mode("combined");
  const augment::StreamKey key{o.plan.seed, 1, 1, 1};  // view pair 1, view 1 (frame t2), plan pair 1
  const auto want = augment::apply_view(augment::draw_view_params(config, key, pair.rgb[1].size()), config, pair.rgb[1],
                                        pair.depth[1]);
  const auto file = shards::h5::open_file(dir / "c" / "shard-00000.h5");
  const auto views = shards::h5::open_dataset(file, "view_rgb");
  ASSERT_EQ(shards::h5::dims(views), (std::vector<hsize_t>{6, 2, 2, 224, 224, 3}));
  std::vector<std::uint8_t> row(2 * 2 * 224 * 224 * 3);
  shards::h5::read_rows(views, H5T_NATIVE_UINT8, 1, 1, row.data());
  const cv::Mat got(224, 224, CV_8UC3, row.data() + 3 * 224 * 224 * 3);  // [v = 1][k = 1]
  EXPECT_EQ(cv::norm(got, want.rgb, cv::NORM_INF), 0);
}

TEST(PairCacheBuilder, RerunOfACompleteCacheWithAShortLastShardChangesNothing) {
  test::ScratchDir dir("build");
  build_pair_cache(test::catalog_entries(5), test::small_cache_options(dir / "c"),
                   test::encoded_frames);  // 15 pairs: 4 + 4 + 4 + 3
  const std::string manifest = read_file(dir / "c" / "manifest.json");
  const auto before = test::cache_digests(dir / "c");
  ASSERT_EQ(before.size(), 4u);
  int loads = 0;
  auto counting = [&](const ntu::CatalogEntry& e, const std::vector<long>& f, cv::Size s) {
    ++loads;
    return test::encoded_frames(e, f, s);
  };
  const auto report = build_pair_cache(test::catalog_entries(5), test::small_cache_options(dir / "c"), counting);
  EXPECT_EQ(loads, 0);
  EXPECT_EQ(report.written_shards, 0);
  EXPECT_EQ(report.pairs, 15);
  EXPECT_EQ(read_file(dir / "c" / "manifest.json"), manifest);
  EXPECT_EQ(test::cache_digests(dir / "c"), before);
  EXPECT_EQ(verify_problem(dir / "c"), "");
}

TEST(PairCacheBuilder, KillAfterTheLastShardBeforeTheCompleteSaveIsFinishedByARerun) {
  test::ScratchDir dir("build");
  build_clean_and_victim(dir);
  // What a kill -9 between the last shard's manifest save and the final one leaves behind.
  auto m = shards::Manifest::load(dir / "c");
  m.complete = false;
  m.save(dir / "c");
  expect_rerun_restores(dir, 4, 0);
}

TEST(PairCacheBuilder, KillBetweenTheLastShardsRenameAndItsManifestEntryRedoesThatShard) {
  test::ScratchDir dir("build");
  build_clean_and_victim(dir);
  auto m = shards::Manifest::load(dir / "c");  // shard-00003.h5 renamed, not yet in the manifest
  m.complete = false;
  m.shards.pop_back();
  m.save(dir / "c");
  expect_rerun_restores(dir, 3, 1);
}

TEST(PairCacheBuilder, MaterialisedViewsMatchTheBatchIteratorAfterADefectiveSample) {
  test::ScratchDir dir("build");
  const auto all = test::catalog_entries(3);
  const std::string bad = all[0].id.str();  // plan pairs 0..2 fail: cache pair 0 is plan pair 3
  auto loader = [&](const ntu::CatalogEntry& e, const std::vector<long>& f, cv::Size s) {
    if (e.id.str() == bad) fail(Where::in_sample(bad, f[0]), "cannot decode");
    return test::encoded_frames(e, f, s);
  };
  auto o = test::small_cache_options(dir / "c");
  o.height = 64;
  o.width = 96;
  o.views = 1;
  o.shard_pairs = 100;
  build_pair_cache(all, o, loader);
  shards::ShardReader reader(dir / "c");
  ASSERT_EQ(reader.size(), 6u);
  EXPECT_EQ(reader.meta(0).plan_pair, 3);
  EXPECT_EQ(reader.meta(5).plan_pair, 8);

  batches::BatchConfig config;
  config.batch_size = 6;
  config.drop_last = false;
  config.seed = o.plan.seed;
  config.threads = 1;
  config.augment = augment::AugmentConfig::for_mode("combined");
  batches::AugmentedBatchIterator batches(reader, config);
  const auto batch = batches.next();  // epoch 0 = view pair 0 of the stored views
  ASSERT_TRUE(batch.has_value());
  const std::size_t slot =
      static_cast<std::size_t>(std::find(batch->pairs.begin(), batch->pairs.end(), 0) - batch->pairs.begin());
  ASSERT_LT(slot, batch->size());

  const auto file = shards::h5::open_file(dir / "c" / "shard-00000.h5");
  std::vector<std::uint8_t> row(2 * 224 * 224 * 3);
  shards::h5::read_rows(shards::h5::open_dataset(file, "view_rgb"), H5T_NATIVE_UINT8, 0, 1, row.data());
  const std::size_t plane = 224 * 224;
  std::vector<float> want(3 * plane);
  for (int k = 0; k < 2; ++k) {
    augment::normalize_rgb(cv::Mat(224, 224, CV_8UC3, row.data() + k * 3 * plane), want.data());
    EXPECT_EQ(0, std::memcmp(want.data(), batch->views[k].rgb.data() + slot * 3 * plane, 3 * plane * sizeof(float)))
        << "view " << k;
  }
}
