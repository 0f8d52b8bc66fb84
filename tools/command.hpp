#pragma once
// The subcommand registry: `timclr <group> <verb> [options]`. Each verb lives in its own file
// (tools/<group>_<verb>.cpp) and is listed once in the table in registry.cpp.
#include <string>
#include <vector>

namespace timclr::cli {

// A verb's entry point receives its own arguments (argv[0] is "timclr <group> <verb>") and
// returns the process exit status.
using CommandMain = int (*)(int argc, char** argv);

struct Command {
  const char* group;
  const char* verb;  // "" = the group's default verb (`timclr pretrain --learner ...`)
  const char* summary;
  CommandMain run;  // nullptr: the verb lives in the sibling executable timclr-learn
};

struct Group {
  const char* name;
  const char* summary;
};

const std::vector<Command>& commands();
const std::vector<Group>& groups();

}  // namespace timclr::cli
