// The progress line of long jobs (libdata/core/progress.hpp): the ETA waits for the pace.
#include <gtest/gtest.h>

#include <chrono>
#include <regex>
#include <thread>

#include "libdata/core/progress.hpp"

namespace timclr {
namespace {

// The ETA of `line` in seconds, or -1 when it shows none.
long eta_seconds(const std::string& line) {
  std::smatch m;
  if (!std::regex_search(line, m, std::regex(R"(ETA (\d+):(\d\d):(\d\d))"))) return -1;
  return std::stol(m[1]) * 3600 + std::stol(m[2]) * 60 + std::stol(m[3]);
}

TEST(Progress, TheEtaSkipsTheStartUpAndWaitsUntilThePaceIsSeen) {
  Progress p("job", 100, "steps");
  p.set_interactive(false);
  p.set_log_interval(0);
  // A slow start-up (a model built, a cache opened), then one item: nothing to time yet.
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  p.advance();
  EXPECT_NE(p.line().find("ETA settling"), std::string::npos) << p.line();
  p.advance();
  EXPECT_NE(p.line().find("ETA settling"), std::string::npos) << p.line();
  // Then 10 ms an item: 97 items left take about a second, not the 60 s that the start-up's
  // pace (600 ms for the first item) would say.
  for (int k = 0; k < 2; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    p.advance();
  }
  const long eta = eta_seconds(p.line());
  EXPECT_GE(eta, 0) << p.line();
  EXPECT_LE(eta, 10) << p.line();
  p.finish();
}

TEST(Progress, AResumedJobTimesOnlyWhatItRuns) {
  Progress p("job", 10, "steps");
  p.set_interactive(false);
  p.set_log_interval(0);
  p.skip(7);
  EXPECT_EQ(p.line().find("ETA"), std::string::npos) << p.line();  // nothing run yet
  p.advance();
  EXPECT_NE(p.line().find("ETA settling"), std::string::npos) << p.line();
  p.advance(2);
  EXPECT_EQ(p.line().find("ETA"), std::string::npos) << p.line();  // done: no ETA
  EXPECT_NE(p.line().find("10/10 steps"), std::string::npos) << p.line();
  p.finish();
}

}  // namespace
}  // namespace timclr
