// The `timclr` front end: help, version, unknown commands.
#include <gtest/gtest.h>

#include "support/test_support.hpp"

using timclr::test::run_timclr;

TEST(Cli, VersionPrintsProjectVersion) {
  const auto r = run_timclr("--version");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.output.find("timclr 0."), std::string::npos) << r.output;
}

TEST(Cli, HelpListsGroups) {
  const auto r = run_timclr("--help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.output.find("synth"), std::string::npos);
  EXPECT_NE(r.output.find("ntu"), std::string::npos);
}

TEST(Cli, GroupHelpListsVerbs) {
  const auto r = run_timclr("synth --help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.output.find("ntu"), std::string::npos) << r.output;
}

TEST(Cli, UnknownCommandIsAnErrorWithStatus2) {
  EXPECT_EQ(run_timclr("nosuchgroup").status, 2);
  EXPECT_EQ(run_timclr("synth nosuchverb").status, 2);
}
