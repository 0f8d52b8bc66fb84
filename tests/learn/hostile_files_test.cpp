// The state-dict reader on hostile files (tests/learn/hostile_pickles.py writes them): every one is
// a DataError naming the file and the cause, never a crash, a hang, memory out of proportion to
// the file, or heap bytes copied into a tensor.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>

#include <map>
#include <sstream>

#include "learn/learn_fixture.hpp"
#include "libdata/core/error.hpp"
#include "liblearn/io/state_dict.hpp"
#include "support/test_support.hpp"

namespace timclr::learn {
namespace {

using test::run_command;
using test::ScratchDir;
using test::torch_python;

std::string reference_dir() {
  const std::string script = test::reference_script();
  return script.substr(0, script.rfind('/'));
}

std::string refusal(const std::filesystem::path& file) {
  try {
    read_state_dict(file);
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

long peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024;
}

TEST(HostileFiles, EveryCaseIsRefusedNamingTheFileAndTheCause) {
  ASSERT_FALSE(torch_python().empty());
  ScratchDir dir("learn-hostile");
  const auto gen = run_command("/usr/bin/python3 " + reference_dir() + "/hostile_pickles.py " + dir.path().string());
  ASSERT_EQ(gen.status, 0) << gen.output;
  const auto ok = read_state_dict(dir / "ok.pt");
  ASSERT_EQ(ok.tensors.count("w"), 1u);
  EXPECT_TRUE(torch::equal(ok.tensors.at("w"), torch::arange(4, torch::kFloat32)));
  const std::map<std::string, std::string> cause = {
      {"self_list", "nested deeper"},
      {"deep_lists", "nested deeper"},
      {"short_record", "not a whole number"},
      {"partial_record", "not a whole number"},
      {"offset_wrap", "reaches element"},
      {"offset_past", "reaches element"},
      {"stride_zero", "elements reaches"},
      {"size_overflow", "overflow"},
      {"negative_stride", "negative size or stride"},
      {"memo_index", "memo index"},
      {"pickle_bomb", "a pickle bomb?"},
      {"deflated", "is compressed"},
      {"bit_flip", "fails its CRC-32 check"},
      {"empty", "the file is empty"},
      {"text", "a text file, not a torch.save file"},
      {"truncated", "not a complete zip archive"},
      {"pickled_module", "holds a pickled Python object (torch.nn.modules.linear.Linear)"},
      {"no_version", "the archive has no version record"},
      {"version_99", "archive format version '99' is not one this libtorch reads"},
      {"version_text", "archive format version 'three' is not one"},
      {"two_folders", "records in two folders ('archive' and 'other')"},
      {"no_folder", "record 'data.pkl' is not in the archive's folder"},
  };
  const long before = peak_rss_mb();
  for (const auto& [name, why] : cause) {
    SCOPED_TRACE(name);
    const auto file = dir / (name + ".pt");
    const auto message = refusal(file);
    ASSERT_FALSE(message.empty()) << "accepted";
    EXPECT_NE(message.find(file.string()), std::string::npos) << message;
    EXPECT_NE(message.find(why), std::string::npos) << message;
  }
  // The memo, stride-0, deep and bomb cases once took GBs; none may now. Under AddressSanitizer
  // freed memory waits in its 256 MB quarantine and every block has redzones, so the same
  // cases take more there (236 MB measured in CI's sanitizer suite).
#ifdef __SANITIZE_ADDRESS__
  constexpr long kBoundMb = 600;
#else
  constexpr long kBoundMb = 200;
#endif
  EXPECT_LT(peak_rss_mb() - before, kBoundMb) << "peak RSS grew by " << peak_rss_mb() - before << " MB";
}

// Found by fuzzing (tests/fuzz/corpus/fuzz_state_dict/finding-no-version-record-leak.pt): an
// archive without a version record passed the zip index, then PyTorchStreamReader threw in its
// constructor and leaked its zip reader (LeakSanitizer). The layout and the version are checked
// before it is constructed; records in two folders and a version out of range are refused too.
TEST(HostileFiles, AnArchiveWithoutAVersionRecordIsRefusedBeforeLibtorchOpensIt) {
  const auto file = std::filesystem::path(TIMCLR_SOURCE_DIR) / "tests/fuzz/corpus/fuzz_state_dict" /
                    "finding-no-version-record-leak.pt";
  std::string message;
  try {
    read_state_dict(file);
  } catch (const DataError& e) {
    message = e.what();
  }
  // (minimised, its one record's name is not even in a folder: refused before the version check)
  EXPECT_NE(message.find("not a file torch.save wrote"), std::string::npos) << message;
  EXPECT_NE(message.find("finding-no-version-record-leak.pt"), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;  // the record's name made printable
  // The second: a version record whose directory entry says 2 bytes stored, 590082 long.
  message.clear();
  try {
    read_state_dict(file.parent_path() / "finding-version-sizes-disagree-leak.pt");
  } catch (const DataError& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("says 2 bytes stored but 590082 bytes long"), std::string::npos) << message;
}

TEST(HostileFiles, WrappersAreUnwrappedAndSaid) {
  ScratchDir dir("learn-hostile-wrappers");
  ASSERT_EQ(run_command("/usr/bin/python3 " + reference_dir() + "/hostile_pickles.py " + dir.path().string()).status,
            0);
  const auto wrapped = read_state_dict(dir / "wrapped.pt");
  ASSERT_EQ(wrapped.tensors.count("w"), 1u);
  ASSERT_EQ(wrapped.notes.size(), 1u);
  EXPECT_NE(wrapped.notes[0].find("'state_dict' entry"), std::string::npos) << wrapped.notes[0];
  const auto ddp = read_state_dict(dir / "ddp.pt");
  ASSERT_EQ(ddp.tensors.count("w"), 1u);
  ASSERT_EQ(ddp.notes.size(), 1u);
  EXPECT_NE(ddp.notes[0].find("'module.' prefix"), std::string::npos) << ddp.notes[0];
}

TEST(HostileFiles, OnlyRegularFilesAreOpened) {
  ScratchDir dir("learn-hostile-fifo");
  const auto fifo = dir / "fifo.pt";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  for (const std::filesystem::path& p : {fifo, std::filesystem::path("/dev/zero"), dir.path()}) {
    const auto message = refusal(p);  // would block (FIFO) or read forever (/dev/zero)
    EXPECT_NE(message.find("not a regular file"), std::string::npos) << p << ": " << message;
  }
  EXPECT_NE(refusal(dir / "absent.pt").find("no such file"), std::string::npos);
}

}  // namespace
}  // namespace timclr::learn
