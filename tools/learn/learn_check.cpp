// timclr learn check: command lines of timclr checked as their verbs would parse them, without
// running them (tools/command_check.hpp). Standard input: a JSON list of argument lists
// ([["pretrain", "--shards", "…", …], …]); standard output: a JSON list, one entry each,
// {"outcome": "parses" | "refused" | "no_verb", "verb", "error"}. What `timclr study` asks of
// timclr-learn for the steps' learner commands, which `timclr` itself does not hold.
#include <iostream>
#include <iterator>

#include <nlohmann/json.hpp>

#include "libdata/core/error.hpp"
#include "tools/cli.hpp"
#include "tools/command_check.hpp"

namespace timclr::cli {

int learn_check(int argc, char** argv) {
  po::options_description options("options");
  auto parsed = parse(argc, argv, "timclr learn check < COMMANDS.json", options);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    const std::string text{std::istreambuf_iterator<char>(std::cin), std::istreambuf_iterator<char>()};
    nlohmann::json lines;
    try {
      lines = nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception& e) {
      fail(std::string("timclr learn check: standard input is not JSON: ") + e.what());
    }
    if (!lines.is_array()) fail("timclr learn check: expected a JSON list of argument lists");
    nlohmann::json out = nlohmann::json::array();
    for (const auto& line : lines) {
      if (!line.is_array()) fail("timclr learn check: expected a JSON list of argument lists");
      std::vector<std::string> args;
      for (const auto& a : line) {
        if (!a.is_string()) fail("timclr learn check: an argument is not a string: " + a.dump());
        args.push_back(a.get<std::string>());
      }
      const auto c = check_command(args);
      const char* outcome = c.outcome == CommandCheck::Outcome::parses    ? "parses"
                            : c.outcome == CommandCheck::Outcome::refused ? "refused"
                                                                          : "no_verb";
      out.push_back({{"outcome", outcome}, {"verb", c.verb}, {"error", c.error}});
    }
    std::cout << out.dump() << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
