#pragma once
// A command line of `timclr` checked without running it (ParseCheck, cli.hpp): the verb it
// names is found in the registry and parses the arguments as it would, doing no work. What a
// study checks its steps' commands with at plan time.
#include <string>
#include <vector>

namespace timclr::cli {

struct CommandCheck {
  enum class Outcome { parses, refused, no_verb, in_learn_executable };
  Outcome outcome = Outcome::parses;
  std::string verb;   // "timclr pretrain", "timclr labels shards"
  std::string error;  // refused: the verb's message (or its exit status); no_verb: what was asked
};

// `args` without the program name ({"labels", "shards", "--size", "96", ...}). A learner verb
// in an executable that does not hold it (`timclr`) is in_learn_executable: check it with
// `timclr learn check` in timclr-learn.
CommandCheck check_command(const std::vector<std::string>& args);

}  // namespace timclr::cli
