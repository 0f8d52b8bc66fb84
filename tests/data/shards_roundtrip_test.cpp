// HDF5 pair shards: writer → reader round trip, byte-identical rewrites, verify catches damage.
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <thread>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/shards/h5.hpp"
#include "libdata/shards/manifest.hpp"
#include "libdata/shards/shard_file.hpp"
#include "libdata/shards/shard_reader.hpp"
#include "libdata/shards/shard_writer.hpp"
#include "support/test_support.hpp"

using namespace timclr;
using namespace timclr::shards;
namespace fs = std::filesystem;

namespace {

constexpr int kH = 24, kW = 32;

PairRecord make_pair(int n) {
  PairRecord p;
  cv::RNG rng(static_cast<std::uint64_t>(n) + 1);  // the same pair for the same n
  for (int k = 0; k < 2; ++k) {
    p.rgb[k] = cv::Mat(kH, kW, CV_8UC3);
    p.depth[k] = cv::Mat(kH, kW, CV_16UC1);
    rng.fill(p.rgb[k], cv::RNG::UNIFORM, 0, 256);
    rng.fill(p.depth[k], cv::RNG::UNIFORM, 0, 8000);
    p.rgb[k].at<cv::Vec3b>(0, 0) = cv::Vec3b(static_cast<uchar>(n), static_cast<uchar>(k), 7);
  }
  p.meta = {"S001C002P003R002A0" + std::to_string(10 + n % 90), n, n + 50, 1, 2, 3, 2, 10 + n % 90, 100 + n};
  return p;
}

// The build parameters of a kH x kW shard (deflate 1, registration "defaults").
BuildParameters geometry(int height = kH) {
  BuildParameters p;
  p.height = height;
  p.width = kW;
  p.registration = "defaults";
  return p;
}

void write_shard(const fs::path& path, int pairs, int first = 0) {
  ShardWriter w(path, geometry(), first);
  for (int i = 0; i < pairs; ++i) w.append(make_pair(first + i));
  w.finish();
}

bool same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a.reshape(1) != b.reshape(1)) == 0;
}

// A one-shard cache with a manifest that describes it.
void write_cache(const fs::path& dir, int pairs) {
  fs::create_directories(dir);
  write_shard(dir / "shard-00000.h5", pairs);
  Manifest m;
  m.parameters.height = kH;
  m.parameters.width = kW;
  m.parameters.registration = "defaults";
  m.plan = {"plan", pairs, 0, pairs};
  m.complete = true;
  m.shards.push_back({"shard-00000.h5", pairs, 0, pairs, file_digest(dir / "shard-00000.h5"), make_pair(0).meta.sample,
                      make_pair(pairs - 1).meta.sample});
  m.save(dir);
}

}  // namespace

TEST(ShardWriter, PairsReadBackBitForBit) {
  test::ScratchDir dir("shards");
  write_shard(dir / "a.h5", 3);
  PairShardFile f(dir / "a.h5");
  ASSERT_EQ(f.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const PairRecord want = make_pair(i), got = f.read(static_cast<std::size_t>(i));
    for (int k = 0; k < 2; ++k) {
      EXPECT_TRUE(same(want.rgb[k], got.rgb[k])) << "pair " << i << " frame " << k;
      EXPECT_TRUE(same(want.depth[k], got.depth[k])) << "pair " << i << " frame " << k;
    }
    EXPECT_EQ(got.meta.sample, want.meta.sample);
    EXPECT_EQ(got.meta.t1, want.meta.t1);
    EXPECT_EQ(got.meta.t2, want.meta.t2);
    EXPECT_EQ(got.meta.action, want.meta.action);
    EXPECT_EQ(got.meta.plan_pair, want.meta.plan_pair);
    EXPECT_EQ(got.meta.performer, 3);
  }
}

TEST(ShardWriter, EqualContentGivesByteIdenticalFiles) {
  test::ScratchDir dir("shards");
  write_shard(dir / "a.h5", 4);
  write_shard(dir / "b.h5", 4);
  EXPECT_EQ(file_digest(dir / "a.h5"), file_digest(dir / "b.h5"));
}

TEST(ShardWriter, UnfinishedShardLeavesNoFile) {
  test::ScratchDir dir("shards");
  {
    ShardWriter w(dir / "a.h5", geometry());
    w.append(make_pair(0));
  }
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(ShardWriter, WrongFrameSizeNamesTheSample) {
  test::ScratchDir dir("shards");
  ShardWriter w(dir / "a.h5", geometry(kH + 2));
  try {
    w.append(make_pair(0));
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("S001C002P003R002A010"), std::string::npos) << e.what();
  }
}

TEST(ShardWriter, EmptyShardIsReadable) {
  test::ScratchDir dir("shards");
  write_shard(dir / "a.h5", 0);
  EXPECT_EQ(PairShardFile(dir / "a.h5").size(), 0u);
}

TEST(ShardReader, ReadsPairsAndBatchesInRequestedOrder) {
  test::ScratchDir dir("cache");
  write_cache(dir.path(), 5);
  ShardReader reader(dir.path());
  ASSERT_EQ(reader.size(), 5u);
  const auto batch = reader.read_batch({4, 1, 3});
  ASSERT_EQ(batch.size(), 3u);
  EXPECT_EQ(batch[0].meta.t1, 4);
  EXPECT_EQ(batch[1].meta.t1, 1);
  EXPECT_TRUE(same(batch[2].rgb[1], make_pair(3).rgb[1]));
  EXPECT_THROW(reader.read(5), DataError);
}

TEST(ShardReader, RefusesAnIncompleteCache) {
  test::ScratchDir dir("cache");
  write_cache(dir.path(), 2);
  Manifest m = Manifest::load(dir.path());
  m.complete = false;
  m.save(dir.path());
  EXPECT_THROW(ShardReader{dir.path()}, DataError);
}

TEST(VerifyCache, AcceptsAnIntactCache) {
  test::ScratchDir dir("cache");
  write_cache(dir.path(), 3);
  const auto report = verify_cache(dir.path());
  EXPECT_TRUE(report.ok()) << (report.problems.empty() ? "" : report.problems[0]);
  EXPECT_EQ(report.pairs, 3);
}

TEST(VerifyCache, ReportsACorruptShard) {
  test::ScratchDir dir("cache");
  write_cache(dir.path(), 3);
  {
    std::fstream f(dir / "shard-00000.h5", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(5000);
    f.put('\x5a');
  }
  const auto report = verify_cache(dir.path());
  ASSERT_FALSE(report.ok());
  EXPECT_NE(report.problems[0].find("digest"), std::string::npos) << report.problems[0];
}

TEST(VerifyCache, ReportsAMissingShardAndAWrongCount) {
  test::ScratchDir dir("cache");
  write_cache(dir.path(), 3);
  Manifest m = Manifest::load(dir.path());
  m.shards[0].pairs = 2;
  m.save(dir.path());
  EXPECT_FALSE(verify_cache(dir.path()).ok());
  fs::remove(dir / "shard-00000.h5");
  const auto report = verify_cache(dir.path());
  ASSERT_FALSE(report.ok());
  EXPECT_NE(report.problems.back().find("missing"), std::string::npos) << report.problems.back();
}

TEST(Manifest, MalformedManifestNamesTheKey) {
  test::ScratchDir dir("cache");
  write_cache(dir.path(), 1);
  auto j = read_json(dir / kManifestName);
  j.erase("shards");
  write_json_atomic(dir / kManifestName, j);
  try {
    Manifest::load(dir.path());
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("shards"), std::string::npos) << e.what();
  }
}

TEST(Manifest, DifferingParameterIsNamed) {
  BuildParameters a, b;
  EXPECT_EQ(differing_parameter(a, b), "");
  b.plan.delta_t = 30;
  EXPECT_EQ(differing_parameter(a, b), "delta_t");
  b = a;
  b.plan.mode = pairs::PairMode::kNaturalOnly;
  EXPECT_EQ(differing_parameter(a, b), "mode");
  b = a;
  b.worker = 2;
  EXPECT_EQ(differing_parameter(a, b), "worker");
  EXPECT_EQ(differing_parameter(a, b, true), "");
}

TEST(ShardReader, ConcurrentReadsReturnTheRightPairs) {
  test::ScratchDir dir("cache");
  write_cache(dir.path(), 8);
  const ShardReader reader(dir.path());
  std::vector<std::thread> threads;
  std::atomic<int> wrong{0};
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      for (int k = 0; k < 16; ++k) {
        const int i = (t * 5 + k) % 8;
        if (!same(reader.read(static_cast<std::size_t>(i)).depth[1], make_pair(i).depth[1])) ++wrong;
      }
    });
  for (auto& th : threads) th.join();
  EXPECT_EQ(wrong.load(), 0);
}

TEST(PairShardFile, DirectChunkDecodingEqualsHdf5sOwnFilterPipeline) {
  test::ScratchDir dir("shards-direct");
  write_shard(dir / "a.h5", 2);
  const PairShardFile f(dir / "a.h5");
  const PairRecord ours = f.read(1);
  // HDF5 decoding the same row through its shuffle + deflate filters.
  cv::Mat rgb(2 * kH, kW, CV_8UC3), depth(2 * kH, kW, CV_16UC1);
  h5::read_rows(h5::open_dataset(f.file(), "rgb"), H5T_NATIVE_UINT8, 1, 1, rgb.data);
  h5::read_rows(h5::open_dataset(f.file(), "depth"), H5T_NATIVE_UINT16, 1, 1, depth.data);
  for (int k = 0; k < 2; ++k) {
    EXPECT_TRUE(same(ours.rgb[k], rgb.rowRange(k * kH, (k + 1) * kH))) << k;
    EXPECT_TRUE(same(ours.depth[k], depth.rowRange(k * kH, (k + 1) * kH))) << k;
  }
}

TEST(PairShardFile, CorruptChunkIsAnErrorNamingFileAndRow) {
  test::ScratchDir dir("shards-corrupt-chunk");
  write_shard(dir / "a.h5", 2);
  std::vector<std::uint8_t> stored;
  {
    const PairShardFile f(dir / "a.h5");
    stored = f.read_stored(1).rgb;
  }
  // Flip bytes inside the stored rgb chunk of row 1, found by its content in the file.
  std::string bytes = read_file(dir / "a.h5");
  const auto at = bytes.find(std::string(stored.begin(), stored.begin() + 64));
  ASSERT_NE(at, std::string::npos);
  for (std::size_t i = at + 8; i < at + 40; ++i) bytes[i] = static_cast<char>(~bytes[i]);
  std::ofstream(dir / "a.h5", std::ios::binary | std::ios::trunc) << bytes;
  const PairShardFile f(dir / "a.h5");
  EXPECT_NO_THROW(f.read(0));
  try {
    f.read(1);
    FAIL() << "a corrupt chunk decoded";
  } catch (const DataError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("a.h5"), std::string::npos) << msg;
    EXPECT_NE(msg.find("row 1"), std::string::npos) << msg;
  }
}

TEST(H5Wrapper, EveryCallTakesTheLibraryLockItself) {
  test::ScratchDir dir("h5-lock");
  std::atomic<bool> created{false};
  std::thread writer;
  {
    const auto held = h5::lock_library();
    writer = std::thread([&] {
      h5::Handle file = h5::create_file(dir / "f.h5");  // the writer's path: no lock taken by the caller
      h5::set_attribute(file, "n", std::int64_t{7});
      created = true;
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    EXPECT_FALSE(created) << "create_file ran while another thread held the HDF5 lock";
  }
  writer.join();
  EXPECT_TRUE(created);
  EXPECT_EQ(h5::int_attribute(h5::open_file(dir / "f.h5"), "n"), 7);
}

TEST(Manifest, BuildParametersKeepThePairModeAndRefuseAnUnknownOne) {
  BuildParameters p;
  p.plan.mode = pairs::PairMode::kAugmentOnly;
  p.plan.delta_t = 12;
  auto j = p.to_json();
  EXPECT_EQ(j["mode"], "augment-only");
  const BuildParameters back = BuildParameters::from_json(j);
  EXPECT_EQ(back.plan.mode, pairs::PairMode::kAugmentOnly);
  EXPECT_EQ(back.plan.delta_t, 12);
  j["mode"] = "both";
  try {
    BuildParameters::from_json(j);
    ADD_FAILURE() << "an unknown mode was accepted";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("manifest parameters"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'both'"), std::string::npos) << e.what();
  }
}

TEST(Manifest, ValidateNamesTheParameterNotAFlag) {
  BuildParameters p;
  p.width = 320;
  EXPECT_NO_THROW(validate(p));
  p.deflate_level = 12;
  try {
    validate(p);
    ADD_FAILURE() << "deflate_level 12 was accepted";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("deflate_level must be in 0..9"), std::string::npos) << e.what();
  }
}
