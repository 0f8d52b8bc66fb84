// The checkpoint writer under write failures (the WriteEnv seam): whichever write, fsync or
// rename fails, save_checkpoint ends in a DataError, the previous checkpoint stays byte for byte,
// and no temporary file is left behind.
#include <gtest/gtest.h>

#include <torch/torch.h>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "liblearn/train/checkpoint.hpp"
#include "support/test_support.hpp"

namespace timclr::learn {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  return out;
}

TEST(Checkpoint, EveryFailedWriteKeepsThePreviousCheckpoint) {
  test::ScratchDir dir("checkpoint-faults");
  torch::manual_seed(0);
  torch::nn::Linear model(64, 32);
  const auto file = dir / "checkpoint.pt";
  save_checkpoint(file, *model, {{"slot/weight", torch::ones({32, 64})}}, {{"step", 1}});
  const std::string before = read_file(file);
  {
    torch::NoGradGuard no_grad;
    model->weight.add_(1);
  }
  long calls = 0;
  {
    const test::FailingEnv counting(0);
    save_checkpoint(dir / "counted.pt", *model, {}, {{"step", 2}});
    calls = counting.calls();
  }
  fs::remove(dir / "counted.pt");
  ASSERT_GE(calls, 3) << "a write, an fsync and a rename at least";
  for (long k = 1; k <= calls; ++k) {
    {
      const test::FailingEnv failing(k);
      try {
        save_checkpoint(file, *model, {}, {{"step", 2}});
        ADD_FAILURE() << "call " << k << " failed but save_checkpoint did not report it";
      } catch (const DataError& e) {
        EXPECT_NE(std::string(e.what()).find("checkpoint.pt"), std::string::npos) << e.what();
      }
    }
    EXPECT_EQ(read_file(file), before) << "the previous checkpoint changed when call " << k << " failed";
    EXPECT_EQ(names_in(dir.path()), std::vector<std::string>{"checkpoint.pt"}) << "after call " << k << " failed";
  }
  save_checkpoint(file, *model, {}, {{"step", 2}});
  torch::nn::Linear loaded(64, 32);
  EXPECT_EQ(load_checkpoint(file, *loaded).meta.at("step"), 2);
  EXPECT_TRUE(torch::equal(loaded->weight, model->weight));
}

}  // namespace
}  // namespace timclr::learn
