// Reliability (issue 12): one writer per directory, readers bounded by what a file's header
// claims, resume checks what verify checks, hostile annotation files and links refused.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <fstream>
#include <opencv2/core.hpp>

#include "libdata/annotations/formats/import_common.hpp"
#include "libdata/annotations/formats/opencv_yaml.hpp"
#include "libdata/core/directory_lock.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/untrusted_input.hpp"
#include "libdata/core/write_env.hpp"
#include "libdata/pipeline/pair_cache_builder.hpp"
#include "libdata/shards/detection_shard_writer.hpp"
#include "libdata/shards/h5.hpp"
#include "libdata/shards/shard_file.hpp"
#include "libdata/shards/shard_reader.hpp"
#include "libdata/shards/shard_writer.hpp"
#include "support/annotation_fixture.hpp"
#include "support/pair_cache_fixture.hpp"
#include "support/test_support.hpp"

using namespace timclr;
namespace fs = std::filesystem;
namespace h5 = timclr::shards::h5;

namespace {

std::string host() {
  char name[256] = {};
  ::gethostname(name, sizeof name - 1);
  return name;
}

// A shard whose header claims `n` pairs of 16 x 24 frames that were never written: chunked
// datasets cost nothing until written, so the file is a few KB whatever n is.
void forge_shard(const fs::path& path, hsize_t n) {
  const h5::Handle f = h5::create_file(path);
  h5::set_attribute(f, "format_version", shards::kPairShardFormatVersion);
  h5::set_attribute(f, "height", std::int64_t{16});
  h5::set_attribute(f, "width", std::int64_t{24});
  h5::create_dataset(f, "rgb", H5T_STD_U8LE, {n, 2, 16, 24, 3}, {{1, 2, 16, 24, 3}, true, true, 1});
  h5::create_dataset(f, "depth", H5T_STD_U16LE, {n, 2, 16, 24}, {{1, 2, 16, 24}, true, true, 1});
  const h5::Handle type = h5::fixed_string_type(shards::kSampleIdLength);
  h5::create_dataset(f, "sample", type.id(), {n}, {{1024}, true, false, 0});
  for (const char* name : {"t1", "t2", "setup", "camera", "performer", "replication", "action"})
    h5::create_dataset(f, name, H5T_STD_I32LE, {n}, {{1024}, true, false, 0});
}

}  // namespace

// --- item 1: one writer per directory ---

TEST(DirectoryLock, SecondLockFailsAtOnceNamingTheHoldersPidAndHost) {
  test::ScratchDir dir("lock");
  const DirectoryLock held(dir / "out", "pairs build");
  const std::string error = test::data_error_of([&] { DirectoryLock second(dir / "out", "pairs build"); });
  EXPECT_NE(error.find("PID " + std::to_string(::getpid())), std::string::npos) << error;
  EXPECT_NE(error.find("host " + host()), std::string::npos) << error;
  EXPECT_NE(error.find((dir / "out").string()), std::string::npos) << error;
}

TEST(DirectoryLock, ReleasedLockCanBeTakenAgainAndLeavesNoFile) {
  test::ScratchDir dir("lock");
  { const DirectoryLock first(dir / "out", "test"); }
  EXPECT_FALSE(fs::exists(dir / "out" / DirectoryLock::kFileName));
  EXPECT_EQ(test::data_error_of([&] { DirectoryLock again(dir / "out", "test"); }), "");
}

TEST(PairCacheBuilder, ASecondWriterOfTheSameCacheFailsWhileTheFirstRuns) {
  test::ScratchDir dir("lock-build");
  std::string second;
  auto o = test::small_cache_options(dir / "c");
  o.after_pair = [&](std::int64_t n) {
    if (n != 2) return;
    auto other = test::small_cache_options(dir / "c");
    other.plan.seed = 5;
    other.overwrite = true;
    second =
        test::data_error_of([&] { pipeline::build_pair_cache(test::catalog_entries(6), other, test::encoded_frames); });
  };
  pipeline::build_pair_cache(test::catalog_entries(6), o, test::encoded_frames);
  EXPECT_NE(second.find("in use by another writer"), std::string::npos) << second;
  EXPECT_NE(second.find("PID " + std::to_string(::getpid())), std::string::npos) << second;
  EXPECT_TRUE(shards::verify_cache(dir / "c").ok());
  EXPECT_EQ(shards::Manifest::load(dir / "c").parameters.plan.seed, 0u);
}

// --- item 4: a header's sizes are checked before they size a buffer ---

TEST(PairShardFile, HeaderClaimingAnAbsurdPairCountIsRefusedNamingTheFile) {
  test::ScratchDir dir("forged");
  forge_shard(dir / "f.h5", hsize_t{1} << 40);
  const std::string error = test::data_error_of([&] { shards::PairShardFile f(dir / "f.h5"); });
  EXPECT_NE(error.find((dir / "f.h5").string()), std::string::npos) << error;
  EXPECT_NE(error.find("1099511627776 pairs"), std::string::npos) << error;
}

TEST(PairShardFile, NeverWrittenShardIsRefusedBeforeItsMetadataIsRead) {
  test::ScratchDir dir("forged");
  forge_shard(dir / "f.h5", 4096);
  const std::string error = test::data_error_of([&] { shards::PairShardFile f(dir / "f.h5"); });
  EXPECT_NE(error.find("never written"), std::string::npos) << error;
}

TEST(VerifyCache, ForgedShardWithAFixedUpDigestIsReportedWithTheManifestsCount) {
  test::ScratchDir dir("forged");
  pipeline::build_pair_cache(test::catalog_entries(6), test::small_cache_options(dir / "c"), test::encoded_frames);
  forge_shard(dir / "c" / "shard-00000.h5", hsize_t{1} << 40);
  auto m = shards::Manifest::load(dir / "c");
  m.shards[0].digest = file_digest(dir / "c" / "shard-00000.h5");
  m.save(dir / "c");
  const auto report = shards::verify_cache(dir / "c");
  ASSERT_FALSE(report.ok());
  EXPECT_NE(report.problems.front().find("holds 1099511627776 pairs, the manifest says 4"), std::string::npos)
      << report.problems.front();
  EXPECT_THROW(shards::ShardReader reader(dir / "c"), DataError);
}

// --- item 7: resume keeps a shard only when it passes what verify checks ---

TEST(PairCacheBuilder, ResumeRebuildsAShardWhosePairCountTheManifestMisstates) {
  test::ScratchDir dir("resume-count");
  pipeline::build_pair_cache(test::catalog_entries(6), test::small_cache_options(dir / "clean"), test::encoded_frames);
  pipeline::build_pair_cache(test::catalog_entries(6), test::small_cache_options(dir / "c"), test::encoded_frames);
  auto m = shards::Manifest::load(dir / "c");
  m.shards[1].pairs = 3;
  m.save(dir / "c");
  const auto report =
      pipeline::build_pair_cache(test::catalog_entries(6), test::small_cache_options(dir / "c"), test::encoded_frames);
  EXPECT_EQ(report.kept_shards, 1);
  EXPECT_EQ(report.pairs, 18);
  const auto problems = shards::verify_cache(dir / "c").problems;
  EXPECT_TRUE(problems.empty()) << problems.front();
  const auto clean = shards::Manifest::load(dir / "clean"), resumed = shards::Manifest::load(dir / "c");
  ASSERT_EQ(clean.shards.size(), resumed.shards.size());
  for (std::size_t k = 0; k < clean.shards.size(); ++k) EXPECT_EQ(clean.shards[k].digest, resumed.shards[k].digest);
}

// --- item 5: annotation YAML beyond any annotation's shape never reaches FileStorage ---

TEST(OpenCvYaml, DeeplyNestedFileIsRefusedNamingFileAndLine) {
  test::ScratchDir dir("yaml");
  std::ofstream(dir / "deep.yml") << "%YAML:1.0\n---\na: " << std::string(100000, '[') << std::string(100000, ']')
                                  << "\n";
  const std::string error =
      test::data_error_of([&] { annotations::read_opencv_annotation(dir / "deep.yml", "deep.yml"); });
  EXPECT_NE(error.find("deep.yml:3"), std::string::npos) << error;
  EXPECT_NE(error.find("nested"), std::string::npos) << error;
}

TEST(OpenCvYaml, OversizedFileIsRefused) {
  test::ScratchDir dir("yaml");
  std::ofstream(dir / "big.yml") << "%YAML:1.0\n---\n# " << std::string(2 << 20, 'x') << "\n";
  const std::string error =
      test::data_error_of([&] { annotations::read_opencv_annotation(dir / "big.yml", "big.yml"); });
  EXPECT_NE(error.find("more than an annotation file can be"), std::string::npos) << error;
}

// --- item 8: links out of the root are outside; messages quote short, printable excerpts ---

TEST(Files, ALinkLeadingOutOfTheRootResolvesOutside) {
  test::ScratchDir dir("links");
  fs::create_directories(dir / "root/img");
  std::ofstream(dir / "outside.png") << "x";
  std::ofstream(dir / "root/img/inside.png") << "x";
  fs::create_symlink(dir / "outside.png", dir / "root/img/link.png");
  fs::create_symlink(dir / "root/img/inside.png", dir / "root/img/ok.png");
  EXPECT_FALSE(resolves_inside(dir / "root", dir / "root/img/link.png"));
  EXPECT_TRUE(resolves_inside(dir / "root", dir / "root/img/ok.png"));
  EXPECT_TRUE(resolves_inside(dir / "root", dir / "root/img/not-yet-there.png"));
  EXPECT_FALSE(resolves_inside(dir / "root", dir / "root/../outside.png"));
}

TEST(Import, ImagePathThroughALinkOutOfTheRootIsRefused) {
  test::ScratchDir dir("links");
  fs::create_directories(dir / "root/img");
  std::ofstream(dir / "outside.png") << "x";
  fs::create_symlink(dir / "outside.png", dir / "root/img/a.png");
  annotations::ImportOptions o;
  o.root = dir / "root";
  const std::string error =
      test::data_error_of([&] { annotations::import_detail::image_path(o, dir / "root/img", "a.png", {"a.txt"}); });
  EXPECT_NE(error.find("symbolic link"), std::string::npos) << error;
}

TEST(Import, AnnotationFileLinkedOutOfTheRootIsSkippedUnread) {
  test::ScratchDir dir("links");
  fs::create_directories(dir / "root/labels");
  std::ofstream(dir / "secret.txt") << "root:x:0:0:secret-first-line\n";
  fs::create_symlink(dir / "secret.txt", dir / "root/labels/a.txt");
  annotations::ImportOptions o;
  o.root = dir / "root";
  annotations::ImportReport report;
  bool read = false;
  annotations::import_detail::for_each_file({dir / "root/labels/a.txt"}, o, report,
                                            [&](const fs::path&, const std::string&) { read = true; });
  EXPECT_FALSE(read);
  ASSERT_EQ(report.skipped.size(), 1u);
  EXPECT_EQ(report.skipped[0].reason.find("secret"), std::string::npos) << report.skipped[0].reason;
  EXPECT_NE(report.skipped[0].reason.find("symbolic link"), std::string::npos) << report.skipped[0].reason;
}

TEST(Errors, ExcerptIsShortAndPrintable) {
  EXPECT_EQ(excerpt("abc"), "abc");
  EXPECT_EQ(excerpt(std::string("a\x1b[2Jb\n", 7)), "a?[2Jb?");
  EXPECT_EQ(excerpt(std::string(100, 'x'), 10), std::string(10, 'x') + "...");
}

// --- item 6: detection shards restart clean ---

TEST(DetectionShards, RerunWritingFewerShardsLeavesNoStaleOrPartialFiles) {
  test::ScratchDir dir("det-rerun");
  const annotations::Dataset d = test::imported_ma(dir, 4);
  test::write_shards(d, dir / "out", 64, 1);
  ASSERT_TRUE(fs::exists(dir / "out/det-00003.h5"));
  std::ofstream(dir / "out/det-00004.h5.partial-999") << "left by a killed run";
  annotations::Dataset fewer = d;
  fewer.images.resize(2);
  test::write_shards(fewer, dir / "out", 64, 1);
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir / "out")) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"det-00000.h5", "det-00001.h5", "manifest.json"}));
}

TEST(DetectionShards, ASecondWriterOfTheSameFolderFails) {
  test::ScratchDir dir("det-lock");
  const annotations::Dataset d = test::imported_ma(dir, 2);
  const DirectoryLock held(dir / "out", "labels shards");
  shards::DetectionShardOptions o;
  o.size = 64;
  const std::string error = test::data_error_of([&] { shards::write_detection_shards(d, dir / "out", o); });
  EXPECT_NE(error.find("PID " + std::to_string(::getpid())), std::string::npos) << error;
}

// --- fault injection: every write / fsync / rename of a small build fails once ---

namespace {

using test::FailingEnv;

}  // namespace

TEST(FaultInjection, EveryFailingWritePointOfAPairBuildEndsInAnErrorAndARerunMatches) {
  test::ScratchDir dir("faults");
  long points = 0;
  {
    FailingEnv counting(0);
    pipeline::build_pair_cache(test::catalog_entries(3), test::small_cache_options(dir / "clean"),
                               test::encoded_frames);
    points = counting.calls();
  }
  ASSERT_GE(points, 6);  // each shard's fsync + rename, manifest writes
  for (long k = 1; k <= points; ++k) {
    const fs::path out = dir / ("k" + std::to_string(k));
    {
      FailingEnv failing(k);
      EXPECT_THROW(
          pipeline::build_pair_cache(test::catalog_entries(3), test::small_cache_options(out), test::encoded_frames),
          DataError)
          << "k = " << k;
    }
    // What the interrupted build lists as complete verifies; a rerun finishes identical.
    if (fs::exists(out / shards::kManifestName)) {
      const auto m = shards::Manifest::load(out);
      for (const auto& entry : m.shards)
        EXPECT_TRUE(shards::verify_shard(out, m, entry).empty()) << "k = " << k << ": " << entry.file;
    }
    pipeline::build_pair_cache(test::catalog_entries(3), test::small_cache_options(out), test::encoded_frames);
    EXPECT_EQ(test::cache_digests(out), test::cache_digests(dir / "clean")) << "k = " << k;
    EXPECT_TRUE(shards::verify_cache(out).ok()) << "k = " << k;
  }
}

TEST(FaultInjection, EveryFailingWritePointOfADetectionShardBuildEndsInAnErrorAndARerunMatches) {
  test::ScratchDir dir("faults-det");
  const annotations::Dataset d = test::imported_ma(dir, 3);
  shards::DetectionShardOptions o;
  o.size = 64;
  o.images_per_shard = 2;
  long points = 0;
  {
    FailingEnv counting(0);
    shards::write_detection_shards(d, dir / "clean", o);
    points = counting.calls();
  }
  ASSERT_GE(points, 3);
  const auto clean = read_json(dir / "clean/manifest.json");
  for (long k = 1; k <= points; ++k) {
    const fs::path out = dir / ("k" + std::to_string(k));
    {
      FailingEnv failing(k);
      EXPECT_THROW(shards::write_detection_shards(d, out, o), DataError) << "k = " << k;
    }
    EXPECT_FALSE(fs::exists(out / "manifest.json")) << "k = " << k << ": a manifest after a failed run";
    shards::write_detection_shards(d, out, o);
    EXPECT_EQ(read_json(out / "manifest.json"), clean) << "k = " << k;
  }
}

// --- item 3: a failed --overwrite leaves the old cache working ---

TEST(PairCacheBuilder, FailedOverwriteKeepsTheOldCacheAndARerunSwapsTheNewOneIn) {
  test::ScratchDir dir("overwrite");
  auto reseeded = test::small_cache_options(dir / "seed5");
  reseeded.plan.seed = 5;
  pipeline::build_pair_cache(test::catalog_entries(6), reseeded, test::encoded_frames);
  pipeline::build_pair_cache(test::catalog_entries(6), test::small_cache_options(dir / "c"), test::encoded_frames);
  auto o = reseeded;
  o.out = dir / "c";
  o.overwrite = true;
  auto crashing = o;
  crashing.after_pair = [](std::int64_t n) {
    if (n == 9) throw std::runtime_error("simulated crash");
  };
  EXPECT_THROW(pipeline::build_pair_cache(test::catalog_entries(6), crashing, test::encoded_frames),
               std::runtime_error);
  const auto kept = shards::verify_cache(dir / "c");
  EXPECT_TRUE(kept.ok()) << kept.problems.front();
  EXPECT_EQ(shards::Manifest::load(dir / "c").parameters.plan.seed, 0u);
  pipeline::build_pair_cache(test::catalog_entries(6), o, test::encoded_frames);
  EXPECT_TRUE(shards::verify_cache(dir / "c").ok());
  EXPECT_EQ(test::cache_digests(dir / "c"), test::cache_digests(dir / "seed5"));
  EXPECT_FALSE(fs::exists(dir / "c" / ".overwrite"));
}

TEST(PairCacheBuilder, SwapInterruptedAfterTheOldManifestWentIsFinishedByTheNextBuild) {
  test::ScratchDir dir("overwrite");
  auto reseeded = test::small_cache_options(dir / "seed5");
  reseeded.plan.seed = 5;
  pipeline::build_pair_cache(test::catalog_entries(6), reseeded, test::encoded_frames);
  // What a kill between the swap's first step (old manifest removed) and its last leaves.
  pipeline::build_pair_cache(test::catalog_entries(6), test::small_cache_options(dir / "c"), test::encoded_frames);
  fs::copy(dir / "seed5", dir / "c" / ".overwrite");
  fs::remove(dir / "c" / shards::kManifestName);
  fs::rename(dir / "c" / ".overwrite" / "shard-00000.h5", dir / "c" / "shard-00000.h5");
  auto o = reseeded;
  o.out = dir / "c";
  const auto report = pipeline::build_pair_cache(test::catalog_entries(6), o, test::encoded_frames);
  EXPECT_EQ(report.written_shards, 0);  // the swap was finished, nothing rebuilt
  EXPECT_TRUE(shards::verify_cache(dir / "c").ok());
  EXPECT_EQ(test::cache_digests(dir / "c"), test::cache_digests(dir / "seed5"));
}

TEST(DetectionShards, VerifyChecksDigestsAndCounts) {
  test::ScratchDir dir("det-verify");
  const annotations::Dataset d = test::imported_ma(dir, 3);
  test::write_shards(d, dir / "out", 64, 2);
  ASSERT_TRUE(shards::is_detection_shard_folder(dir / "out"));
  const auto good = shards::verify_detection_shards(dir / "out");
  EXPECT_TRUE(good.ok()) << good.problems.front();
  EXPECT_EQ(good.images, 3);
  std::ofstream(dir / "out/det-00001.h5", std::ios::app) << "x";
  fs::remove(dir / "out/det-00000.h5");
  const auto bad = shards::verify_detection_shards(dir / "out");
  ASSERT_EQ(bad.problems.size(), 3u);  // missing, digest, totals
  EXPECT_NE(bad.problems[0].find("det-00000.h5: missing"), std::string::npos) << bad.problems[0];
  EXPECT_NE(bad.problems[1].find("det-00001.h5: xxh128 digest differs"), std::string::npos) << bad.problems[1];
}

TEST(PairCacheBuilder, ShardsLargerThanReadersAcceptAreRefusedUpFront) {
  test::ScratchDir dir("big-shards");
  auto o = test::small_cache_options(dir / "c");
  o.shard_pairs = static_cast<long>(shards::kMaxShardPairs) + 1;
  const std::string error =
      test::data_error_of([&] { pipeline::build_pair_cache(test::catalog_entries(2), o, test::encoded_frames); });
  EXPECT_NE(error.find("shard_pairs must be in 1..1048576"), std::string::npos) << error;
  EXPECT_FALSE(fs::exists(dir / "c"));
}
