// The `timclr` front end: help, version, unknown commands and flags with suggestions, and every
// verb's help (clean defaults, a usage line naming every flag).
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "support/test_support.hpp"

using timclr::test::exits_saying;
using timclr::test::run_timclr;

TEST(Cli, VersionPrintsProjectVersion) { EXPECT_TRUE(exits_saying(run_timclr("--version"), 0, {"timclr 0."})); }

TEST(Cli, HelpListsGroups) { EXPECT_TRUE(exits_saying(run_timclr("--help"), 0, {"synth", "ntu"})); }

TEST(Cli, GroupHelpListsVerbs) { EXPECT_TRUE(exits_saying(run_timclr("synth --help"), 0, {"ntu"})); }

TEST(Cli, UnknownCommandIsAnErrorWithStatus2) {
  EXPECT_EQ(run_timclr("nosuchgroup").status, 2);
  EXPECT_EQ(run_timclr("synth nosuchverb").status, 2);
}

TEST(Cli, UnknownCommandSuggestsTheNearestAndListsTheGroups) {
  EXPECT_TRUE(exits_saying(run_timclr("labl import"), 2,
                           {"unknown command 'labl import' (did you mean 'labels import'?)", "groups:", "  labels"}));
}

TEST(Cli, UnknownVerbOfAKnownGroupSuggestsTheVerb) {
  EXPECT_TRUE(exits_saying(run_timclr("labels imprt"), 2, {"(did you mean 'labels import'?)", "verbs:"}));
}

TEST(Cli, UnknownGroupSuggestsTheGroup) {
  EXPECT_TRUE(exits_saying(run_timclr("shard"), 2, {"unknown group 'shard' (did you mean 'shards'?)"}));
}

TEST(Cli, NothingNearGetsNoSuggestion) {
  const auto r = run_timclr("synth zzzzzzzz");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.output.find("did you mean"), std::string::npos) << r.output;
}

TEST(Cli, UnknownFlagSuggestsTheNearestFlag) {
  EXPECT_TRUE(
      exits_saying(run_timclr("labels import --fromat ma --root x --out y.json"), 2, {"(did you mean '--format'?)"}));
}

namespace {

// Lines of `text` that start with two spaces and a name: the entries of a group or verb list.
std::vector<std::string> listed_names(const std::string& text) {
  std::vector<std::string> names;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line))
    if (line.size() > 2 && line.compare(0, 2, "  ") == 0 && std::isalpha(static_cast<unsigned char>(line[2])))
      names.push_back(line.substr(2, line.find(' ', 2) - 2));
  return names;
}

// Every "group verb", and with `with_groups` also every group that runs by itself (`timclr
// detect`, `timclr pretrain`: their help lists "[options]" among the verbs).
std::vector<std::string> every_verb(bool with_groups = false) {
  std::vector<std::string> verbs;
  const auto overview = run_timclr("--help").output;
  for (const auto& group : listed_names(overview.substr(overview.find("groups:")))) {
    const auto help = run_timclr(group + " --help");
    if (help.status != 0) continue;  // `learn` has no verbs when liblearn is not built
    const auto listing = help.output.substr(help.output.find("verbs:"));
    if (with_groups && listing.find("\n  [options]") != std::string::npos) verbs.push_back(group);
    for (const auto& verb : listed_names(listing)) verbs.push_back(group + " " + verb);
  }
  return verbs;
}

}  // namespace

TEST(Cli, EveryHelpPrintsDefaultsWithAtMostSixSignificantDigits) {
  const auto verbs = every_verb(/*with_groups=*/true);
  ASSERT_GE(verbs.size(), 20u);
  // A number with seven or more significant digits after a decimal point, such as
  // 0.080000000000000002 (what Boost prints for a double default given without text).
  const std::regex long_float(R"([0-9]*\.[0-9]*[1-9][0-9]*)");
  for (const auto& v : verbs) {
    const auto r = run_timclr(v + " --help");
    EXPECT_EQ(r.status, 0) << v;
    for (std::sregex_iterator m(r.output.begin(), r.output.end(), long_float), end; m != end; ++m) {
      std::string digits = m->str();
      digits.erase(std::remove(digits.begin(), digits.end(), '.'), digits.end());
      digits.erase(0, digits.find_first_not_of('0'));
      digits.erase(digits.find_last_not_of('0') + 1);
      EXPECT_LE(digits.size(), 6u) << v << ": " << m->str();
    }
  }
}

TEST(Cli, EveryUsageLineNamesEveryFlag) {
  for (const auto& v : every_verb()) {
    const auto help = run_timclr(v + " --help").output;
    ASSERT_EQ(help.compare(0, 7, "usage: "), 0) << v << ": " << help;
    const std::string usage = help.substr(0, help.find('\n'));
    const std::regex flag(R"(\n  (?:-[a-z], )?--([a-z0-9-]+))");
    for (std::sregex_iterator m(help.begin(), help.end(), flag), end; m != end; ++m) {
      const std::string name = (*m)[1];
      if (name == "help") continue;
      // A positional argument (dataset, cache, video) is named by its placeholder instead.
      if (usage.find("--" + name) == std::string::npos && name != "dataset" && name != "datasets" && name != "cache" &&
          name != "caches" && name != "video" && name != "run" && name != "shards" && name != "study")
        ADD_FAILURE() << v << ": usage does not name --" << name << "\n" << usage;
    }
  }
}

// A folder where a file is expected is named as such, not as libstdc++'s
// "basic_filebuf::underflow error reading the file".
TEST(Cli, AFolderGivenForADatasetFileIsNamedAsAFolder) {
  const timclr::test::ScratchDir dir("cli-folder");
  const auto r = run_timclr("labels shards " + dir.path().string() + " --split train --out " + (dir / "out").string());
  EXPECT_TRUE(exits_saying(r, 1, {dir.path().string() + ": is a folder", "labels import"}));
  EXPECT_EQ(r.output.find("underflow"), std::string::npos) << r.output;
  EXPECT_TRUE(exits_saying(run_timclr("labels stats " + dir.path().string()), 1, {"is a folder"}));
}
