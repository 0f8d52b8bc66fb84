#pragma once
// Option parsing shared by every verb (Boost.Program_options): --help handling, positional
// arguments, and errors turned into one clear line (with a "did you mean" for a mistyped flag)
// and exit status 2.
#include <boost/program_options.hpp>
#include <functional>
#include <string>

namespace timclr::cli {

namespace po = boost::program_options;

struct Parsed {
  po::variables_map vm;
  bool exit = false;  // --help was printed or parsing failed: return `status` at once
  int status = 0;
};

// Parses argv against `options` (+ `--help`, added here). `positional` maps names to counts
// (-1 = all remaining). `usage` is the one-line synopsis printed with --help and with errors;
// every flag it does not name is appended ("[--seed ARG]", required ones unbracketed), so the
// printed line names every flag. An unknown flag's error suggests the nearest known one.
Parsed parse(int argc, char** argv, const std::string& usage, po::options_description options,
             const po::positional_options_description& positional = {});

// Parse-only mode, for checking a command line without running it (a study's commands at plan
// time): while a ParseCheck lives on this thread, parse() prints nothing and ends every verb right
// after its options parse (exit, status 0 when they parse, 2 when not); error() is then the
// message the verb would have printed (unknown flag with its did-you-mean, a missing or
// malformed value), or empty. Verbs parse before they do any work, so a checked verb does none.
class ParseCheck {
 public:
  ParseCheck();
  ~ParseCheck();
  ParseCheck(const ParseCheck&) = delete;
  ParseCheck& operator=(const ParseCheck&) = delete;
  const std::string& error() const { return error_; }
  void clear() { error_.clear(); }
  // In parse-only mode: keeps `message` as the error (guarded() and parse() call it) and
  // returns true; otherwise returns false.
  static bool record(const std::string& message);

 private:
  std::string error_;
  ParseCheck* previous_;
};

// Runs `body`, turning DataError/std::exception into "timclr: error: ..." and exit status 1.
int guarded(const std::function<int()>& body);

}  // namespace timclr::cli
