// Fuzz-style robustness: hundreds of damaged annotation files per importer. Import must never
// crash, and every failure must be a DataError (or a skipped-file record) naming the file.
#include <gtest/gtest.h>

#include <functional>
#include <iterator>

#include "libdata/annotations/formats/importer.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/random.hpp"
#include "libdata/synth/detection_synth.hpp"
#include "support/test_support.hpp"

namespace an = timclr::annotations;
namespace synth = timclr::synth;
namespace fs = std::filesystem;

namespace {

constexpr int kMutationsPerImporter = 240;

std::string mutate(std::string text, timclr::SplitMix64& rng) {
  const auto at = [&] { return text.empty() ? 0 : static_cast<std::size_t>(rng.next() % text.size()); };
  switch (rng.next() % 9) {
    case 0:  // truncated file
      return text.substr(0, at());
    case 1:  // flipped bytes
      for (int k = 0; k < 1 + rng.between(0, 5) && !text.empty(); ++k)
        text[at()] ^= static_cast<char>(1 << rng.between(0, 7));
      return text;
    case 2: {  // a deleted line (a key, a bracket, a closing tag)
      const std::size_t start = text.rfind('\n', at());
      const std::size_t from = start == std::string::npos ? 0 : start + 1;
      const std::size_t end = text.find('\n', from);
      return text.erase(from, end == std::string::npos ? std::string::npos : end - from + 1);
    }
    case 3:  // non-UTF-8 bytes
      return text.insert(at(), "\xff\xfe\xc3");
    case 4: {  // a negative number
      const std::size_t digit = text.find_first_of("123456789", at());
      return digit == std::string::npos ? text : text.insert(digit, "-");
    }
    case 5: {  // a huge number
      const std::size_t digit = text.find_first_of("0123456789", at());
      return digit == std::string::npos ? text : text.insert(digit, "99999999999999999999");
    }
    case 6: {  // a duplicated chunk (duplicate keys, ids, objects)
      const std::size_t from = at(), len = std::min<std::size_t>(text.size() - from, 1 + rng.next() % 200);
      return text.insert(from, text.substr(from, len));
    }
    case 8: {  // a number no int can hold, or not a number at all (a cast of it would be undefined)
      const std::size_t from = text.find_first_of("0123456789", at());
      if (from == std::string::npos) return text;
      const std::size_t len = text.find_first_not_of("0123456789.", from) - from;
      static const char* const odd[] = {"1e300", "-1e20", "nan", "inf", "4294967297", "-2147483649"};
      return text.replace(from, len, odd[rng.next() % std::size(odd)]);
    }
    default:  // structural noise
      return text.insert(at(), std::string(1, "{}[]:<>\"'&\\-\n\t,#%"[rng.next() % 17]));
  }
}

struct Target {
  std::string format;
  std::vector<std::string> files;  // annotation files (relative) the mutations pick from
};

void fuzz(const Target& t, std::uint64_t seed) {
  timclr::test::ScratchDir dir("ann-fuzz");
  synth::DetectionSynthOptions so;
  so.out = dir.path();
  so.images = 6;
  for (const auto& s : synth::detection_synthesizers())
    if (t.format == s.name) s.run(so);
  an::ImportOptions io;
  io.root = dir.path();
  const auto& importer = an::find_importer(t.format);
  const std::size_t clean_images = importer.run(io).dataset.images.size();
  ASSERT_GT(clean_images, 0u);
  timclr::SplitMix64 rng(seed);
  int rejected = 0;  // mutations that were noticed (a skipped file or a DataError)
  for (int k = 0; k < kMutationsPerImporter; ++k) {
    const std::string rel = t.files[rng.next() % t.files.size()];
    const fs::path file = dir / rel;
    const std::string pristine = timclr::read_file(file);
    const std::string damaged = mutate(pristine, rng);
    timclr::write_file_atomic(file, damaged);
    const std::string name = fs::path(rel).filename().string();
    SCOPED_TRACE("mutation " + std::to_string(k) + " of " + rel);
    try {
      const an::ImportResult r = importer.run(io);
      EXPECT_LE(r.dataset.images.size(), clean_images);
      rejected += !r.report.skipped.empty();
      for (const auto& s : r.report.skipped) EXPECT_NE(s.reason.find(name), std::string::npos) << s.reason;
      for (const auto& w : r.report.warnings) EXPECT_NE(w.find(name), std::string::npos) << w;
    } catch (const timclr::DataError& e) {
      ++rejected;
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << "not a DataError: " << e.what();
    }
    timclr::write_file_atomic(file, pristine);
  }
  // The damage must actually reach the parsers: most mutations break the file.
  EXPECT_GT(rejected, kMutationsPerImporter / 4);
}

}  // namespace

TEST(AnnotationsFuzz, MaSurvivesDamagedYaml) {
  fuzz(
      {"ma", {"Annotations_RGB/seq1_000000.yml", "Annotations_RGB/seq3_000002.yml", "Annotations_RGB/seq5_000004.yml"}},
      1);
}

TEST(AnnotationsFuzz, IodSurvivesDamagedYaml) {
  fuzz({"iod", {"Annotations/frame_000000.yml", "Annotations/frame_000003.yml", "ImageSets/seq1.txt"}}, 2);
}

TEST(AnnotationsFuzz, VocSurvivesDamagedXml) {
  fuzz({"voc", {"Annotations/usar_s0_0000.xml", "Annotations/usar_s2_0002.xml"}}, 3);
}

TEST(AnnotationsFuzz, YoloSurvivesDamagedLabels) {
  fuzz({"yolo", {"labels/usar_s0_0000.txt", "labels/usar_s3_0003.txt", "classes.txt"}}, 4);
}

TEST(AnnotationsFuzz, CocoSurvivesDamagedJson) { fuzz({"coco", {"annotations.json"}}, 5); }
