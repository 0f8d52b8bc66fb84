// What coverage-guided fuzzing found in the data layer's parsers (tests/fuzz/README.md), each a
// unit test beside the input libFuzzer minimised (tests/fuzz/corpus/<target>/finding-*): every one
// must now be refused with a DataError that names the file, as any bad input is.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "libdata/annotations/formats/opencv_yaml.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/json_fields.hpp"
#include "libdata/eval/coco_results.hpp"
#include "libdata/ntu/catalog.hpp"
#include "libdata/registration/depth_to_color.hpp"
#include "libdata/sequences/sequence_catalog.hpp"
#include "libdata/shards/detection_shard_reader.hpp"
#include "libdata/shards/detection_shard_writer.hpp"
#include "libdata/shards/manifest.hpp"
#include "support/test_support.hpp"

namespace timclr {
namespace {

namespace fs = std::filesystem;
using test::data_error_of;
using test::ScratchDir;

fs::path finding(const std::string& target, const std::string& name) {
  return fs::path(TIMCLR_SOURCE_DIR) / "tests/fuzz/corpus" / target / name;
}

std::string bytes_of(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write(const fs::path& file, const std::string& bytes) {
  fs::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary) << bytes;
}

// "2e308" is past double's range: nlohmann's parser throws out_of_range, not parse_error, which
// escaped read_json (every catalog, manifest, study and config) and the COCO readers.
TEST(FuzzFindings, ANumberPastDoublesRangeIsInvalidJson) {
  ScratchDir dir("fuzz-json");
  write(dir / "n.json", bytes_of(finding("fuzz_study", "finding-number-out-of-range.json")));
  auto message = data_error_of([&] { read_json(dir / "n.json"); });
  EXPECT_NE(message.find("invalid JSON"), std::string::npos) << message;
  EXPECT_NE(message.find("n.json"), std::string::npos) << message;
  // The COCO readers parse on their own (non-finite numbers become null first).
  const std::string coco = bytes_of(finding("fuzz_json_files", "finding-coco-number-out-of-range.json"));
  write(dir / "gt.json", coco.substr(1));  // the target's first byte picks the reader
  message = data_error_of([&] { eval::read_coco_ground_truth(dir / "gt.json"); });
  EXPECT_NE(message.find("not valid JSON"), std::string::npos) << message;
  write(dir / "dt.json", "[{\"image_id\": 1, \"score\": 1e999}]");
  message = data_error_of([&] { eval::read_coco_results(dir / "dt.json"); });
  EXPECT_NE(message.find("dt.json"), std::string::npos) << message;
}

// OpenCV's YAML reader let std::length_error out of a malformed key, and never returned on a
// file with a second %YAML directive: both are refused, naming the file (and the line).
TEST(FuzzFindings, OpenCvYamlThatBreaksOpenCvsReaderIsRefused) {
  ScratchDir dir("fuzz-yaml");
  const std::string marker = "\n#--split--#\n";
  auto first_part = [&](const std::string& target, const std::string& name) {
    const std::string all = bytes_of(finding(target, name));
    return all.substr(0, all.find(marker));
  };
  // The DataError that reading `bytes` as the annotation file `name` gives.
  const auto refusal = [&](const std::string& name, const std::string& bytes) {
    write(dir / name, bytes);
    return data_error_of([&] { annotations::read_opencv_annotation(dir / name, name); });
  };
  auto message = refusal("a.yml", first_part("fuzz_import_iod", "finding-yaml-length-error.yml"));
  EXPECT_NE(message.find("a.yml"), std::string::npos) << message;
  message = refusal("b.yml", first_part("fuzz_import_ma", "finding-yaml-second-directive-hang.yml"));
  EXPECT_NE(message.find("b.yml:2"), std::string::npos) << message;
  EXPECT_NE(message.find("a second %YAML directive"), std::string::npos) << message;
  // It also hung on a line that is no "key: value" nor "- " item ("9 5  -"); such lines are
  // refused first, naming the line (this input also has a '%' on line 2, refused before it).
  message = refusal("c.yml", first_part("fuzz_import_iod", "finding-yaml-bare-scalar-hang.yml"));
  EXPECT_NE(message.find("c.yml:2: YAML does not parse"), std::string::npos) << message;
  message = refusal("e.yml", "%YAML:1.0\n            ymax:4\n9 5  -\n g \"");
  EXPECT_NE(message.find("e.yml:3: YAML does not parse: Missing ':'"), std::string::npos) << message;
  // And on a '%' in the middle of a line ("   depth    %Y- L:1.0").
  message = refusal("d.yml", first_part("fuzz_import_ma", "finding-yaml-percent-hang.yml"));
  EXPECT_NE(message.find("d.yml:2: YAML does not parse: '%' outside quotes"), std::string::npos) << message;
  // And on a key with a tag in it ("   depth    !YAML:1.0") before a '-x' line: keys are
  // letters, digits, '_', '-' or '.', a '-' opens a '- ' item, and control characters are refused.
  message = refusal("f.yml", first_part("fuzz_import_ma", "finding-yaml-tag-key-hang.yml"));
  EXPECT_NE(message.find("f.yml:2: YAML does not parse: the key 'depth    !YAML'"), std::string::npos) << message;
  message = refusal("g.yml", "%YAML:1.0\n-a\n");
  EXPECT_NE(message.find("g.yml:2: YAML does not parse: '-' not followed by a space"), std::string::npos) << message;
  message = refusal("h.yml", "%YAML:1.0\nname: a\x01 b\n");
  EXPECT_NE(message.find("h.yml:2: YAML does not parse: control character 1"), std::string::npos) << message;
  // And on a key with '---' inside it (".---fion:", "x---b:") at the margin after an indented
  // first line: such a key is refused.
  message = refusal("i.yml", first_part("fuzz_import_iod", "finding-yaml-dashes-in-key-hang.yml"));
  EXPECT_NE(message.find("i.yml:3: YAML does not parse: the key '.---fion' holds '---'"), std::string::npos) << message;
  message = refusal("j.yml", "%YAML:1.0\n a: 1\nx---b:\n a: 1\n");
  EXPECT_NE(message.find("j.yml:3: YAML does not parse: the key 'x---b' holds '---'"), std::string::npos) << message;
}

// A number past int64 in an NTU catalog is parsed as a double, and converting it to the integer
// field was undefined behaviour (UBSan): every integer field is checked first, naming it.
TEST(FuzzFindings, ACatalogIntegerPastInt64IsNamed) {
  ScratchDir dir("fuzz-catalog");
  const std::string bytes = bytes_of(finding("fuzz_json_files", "finding-catalog-float-to-integer.json"));
  write(dir / "catalog.json", bytes.substr(1));  // the target's first byte picks the reader
  auto message = data_error_of([&] { ntu::Catalog::from_json(read_json(dir / "catalog.json")); });
  EXPECT_NE(message.find("samples[0].mtime_ns: -9.279033582108539e+18 is not a whole number"), std::string::npos)
      << message;
  nlohmann::json j = read_json(dir / "catalog.json");
  j["samples"][0]["stamps"][0]["mtime_ns"] = 5;
  j["samples"][0]["rgb_frames"] = 18446744073709551615ull;
  message = data_error_of([&] { ntu::Catalog::from_json(j); });
  EXPECT_NE(message.find("samples[0].rgb_frames: 18446744073709551615 is out of range"), std::string::npos) << message;
  j["samples"][0]["rgb_frames"] = 70;
  EXPECT_EQ(ntu::Catalog::from_json(j).samples.at(0).rgb_frames, 70);
}

// Finding 15: {"format": []} made a registration table's j.value("format", "") throw nlohmann's
// type_error out of the reader. Every reader's format or kind tag is now tested with tag_is, and
// every one refuses a tag of another type with a DataError (or, for the probes, a plain "no").
TEST(FuzzFindings, AFormatTagOfAnotherTypeIsRefusedByEveryReader) {
  ScratchDir dir("fuzz-tag");
  const std::string bytes = bytes_of(finding("fuzz_json_files", "finding-registration-format-not-a-string.json"));
  ASSERT_EQ(bytes.substr(1), R"({"format":[]})");
  write(dir / "registration.json", bytes.substr(1));
  std::string message = data_error_of([&] { registration::RegistrationTable::load(dir / "registration.json"); });
  EXPECT_NE(message.find("registration.json"), std::string::npos) << message;
  EXPECT_NE(message.find("'format' is not \"timclr-registration\""), std::string::npos) << message;

  const nlohmann::json format_list = {{"format", nlohmann::json::array()}};
  message = data_error_of([&] { ntu::Catalog::from_json(format_list); });
  EXPECT_NE(message.find("'format' is not \"timclr-ntu-catalog\""), std::string::npos) << message;
  message = data_error_of([&] { sequences::SequenceCatalog::from_json(format_list, "seq.json"); });
  EXPECT_NE(message.find("seq.json: not a sequence catalog"), std::string::npos) << message;
  const nlohmann::json kind_list = {{"kind", nlohmann::json::array()}, {"format", "timclr-pair-cache"}};
  message = data_error_of([&] { shards::Manifest::from_json(kind_list, "manifest.json"); });  // past the kind tag
  EXPECT_NE(message.find("manifest.json"), std::string::npos) << message;
  EXPECT_NE(message.find("format_version"), std::string::npos) << message;

  write(dir / "shards/manifest.json", kind_list.dump());
  EXPECT_FALSE(shards::is_detection_shard_folder(dir / "shards"));
  const auto report = shards::verify_detection_shards(dir / "shards");
  ASSERT_EQ(report.problems.size(), 1u);
  EXPECT_NE(report.problems[0].find("not a detection-shard manifest"), std::string::npos) << report.problems[0];
  message = data_error_of([&] { shards::DetectionShardReader reader(dir / "shards"); });
  EXPECT_NE(message.find("not a detection-shard manifest"), std::string::npos) << message;
  const nlohmann::json dataset_number = {
      {"kind", "detection-shards"}, {"format_version", 1}, {"size", 64}, {"dataset", 5}};
  write(dir / "shards/manifest.json", dataset_number.dump());
  message = data_error_of([&] { shards::DetectionShardReader reader(dir / "shards"); });
  EXPECT_NE(message.find("manifest.json: dataset: expected a string"), std::string::npos) << message;
}

// Finding 16: a pair-cache manifest's "delta_t": 2.04e19 (past int64, so nlohmann keeps a double)
// was converted to an integer, undefined behaviour (UBSan). Every integer field of a manifest is
// range-checked first; a seed past int64 but within uint64 still reads.
TEST(FuzzFindings, AManifestIntegerPastInt64IsNamed) {
  ScratchDir dir("fuzz-manifest");
  const std::string bytes = bytes_of(finding("fuzz_json_files", "finding-manifest-integer-past-int64.json"));
  write(dir / "manifest.json", bytes.substr(1));  // the target's first byte picks the reader
  const auto message =
      data_error_of([&] { shards::Manifest::from_json(read_json(dir / "manifest.json"), "manifest.json"); });
  EXPECT_NE(message.find("manifest.json: manifest parameters: manifest: key 'delta_t': 2.04"), std::string::npos)
      << message;
  EXPECT_NE(message.find("is not a whole number in range"), std::string::npos) << message;
  shards::BuildParameters p;
  p.plan.seed = 18446744073709551615ull;
  EXPECT_EQ(shards::BuildParameters::from_json(p.to_json()).plan.seed, p.plan.seed);
  auto j = p.to_json();
  j["height"] = -1.5;
  EXPECT_THROW(shards::BuildParameters::from_json(j), DataError);
}

TEST(JsonFields, TagIsAndTextOrNeverLetNlohmannsTypeErrorOut) {
  const nlohmann::json j = {{"format", "x"}, {"list", nlohmann::json::array()}, {"n", 3}};
  EXPECT_TRUE(tag_is(j, "format", "x"));
  EXPECT_FALSE(tag_is(j, "format", "y"));
  EXPECT_FALSE(tag_is(j, "list", "x"));
  EXPECT_FALSE(tag_is(j, "missing", "x"));
  EXPECT_FALSE(tag_is(nlohmann::json::array({1}), "format", "x"));
  EXPECT_EQ(text_or(j, "format", "d", "f.json"), "x");
  EXPECT_EQ(text_or(j, "missing", "d", "f.json"), "d");
  EXPECT_EQ(text_or(nlohmann::json(7), "format", "d", "f.json"), "d");
  EXPECT_EQ(data_error_of([&] { text_or(j, "list", "d", "f.json", "arms[0]"); }),
            "f.json: arms[0].list: expected a string");
  EXPECT_EQ(data_error_of([&] { text_or(j, "n", "d", "f.json"); }), "f.json: n: expected a string");
}

}  // namespace
}  // namespace timclr
