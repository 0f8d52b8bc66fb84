#pragma once
// timclr-learn, the sibling executable that holds the learner verbs (tools/CMakeLists.txt): its
// path beside this executable, and a run of it whose standard output comes back.
#include <filesystem>
#include <string>
#include <vector>

namespace timclr::cli {

// RUN_DIR/../timclr-learn beside /proc/self/exe (or beside `argv0` when that cannot be read).
std::filesystem::path learn_executable(const char* argv0);

struct LearnOutput {
  int status = -1;     // the exit status; 128 + N when killed by signal N; 127: it could not start
  std::string output;  // its standard output (its standard error is this process's)
};

// Runs timclr-learn with `args` (without the program name), `input` on its standard input.
LearnOutput run_learn_executable(const std::vector<std::string>& args, const std::string& input = {});

}  // namespace timclr::cli
