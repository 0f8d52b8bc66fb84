// `timclr <group> <verb> [options]`: dispatch to the registered verb.
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>

#include <opencv2/core/utils/logger.hpp>

#include "libdata/core/version.hpp"
#if TIMCLR_LEARN_EXECUTABLE
#include "liblearn/core/runtime.hpp"
#endif
#include "libdata/core/suggest.hpp"
#include "tools/command.hpp"
#include "tools/learn_executable.hpp"
#include "tools/omp_wait.hpp"

namespace {

using timclr::cli::commands;
using timclr::cli::groups;

void print_groups(std::ostream& out) {
  out << "groups:\n";
  for (const auto& g : groups())
    out << "  " << g.name << std::string(10 - std::strlen(g.name), ' ') << g.summary << "\n";
}

void print_overview(std::ostream& out) {
  out << "timclr " << timclr::kVersion << ": RGB-D person detection (TimCLR pretraining, MYOLOv4)\n\n"
      << "usage: timclr <group> <verb> [options]\n"
      << "       timclr <group> --help      verbs of a group\n"
      << "       timclr <group> <verb> --help\n"
      << "       timclr --version\n\n";
  print_groups(out);
}

// "labl import" → " (did you mean 'labels import'?)": nearest full command, else nearest group.
std::string suggestion(const std::string& group, const std::string& verb) {
  std::vector<std::string> names;
  if (!verb.empty())
    for (const auto& c : commands()) names.push_back(std::string(c.group) + " " + c.verb);
  std::string hint = timclr::did_you_mean(timclr::nearest(verb.empty() ? group : group + " " + verb, names));
  names.clear();
  for (const auto& g : groups()) names.push_back(g.name);
  if (!hint.empty() || std::find(names.begin(), names.end(), group) != names.end()) return hint;
  return timclr::did_you_mean(timclr::nearest(group, names));
}

bool print_group(const std::string& group, std::ostream& out) {
  bool any = false;
  for (const auto& c : commands()) {
    if (group != c.group) continue;
    if (!any) out << "usage: timclr " << group << " <verb> [options]\n\nverbs:\n";
    any = true;
    const std::string verb = c.verb[0] ? c.verb : "[options]";
    out << "  " << verb << std::string(verb.size() < 12 ? 12 - verb.size() : 1, ' ') << c.summary << "\n";
  }
  return any;
}

// Learner verbs run in timclr-learn beside this executable (only they load libtorch).
int run_in_learn_executable(char** argv) {
  const auto learn = timclr::cli::learn_executable(argv[0]);
  timclr::cli::choose_omp_wait_policy();  // read by libgomp when timclr-learn loads it (omp_wait.hpp)
  execv(learn.c_str(), argv);
  std::cerr << "timclr: cannot run " << learn.string() << ": " << std::strerror(errno)
            << " (the learner verbs live there; was timclr built with TIMCLR_BUILD_LEARN?)\n";
  return 127;
}

int run_command(const timclr::cli::Command& c, int argc, char** argv, int consumed, char** original) {
  if (!c.run) return run_in_learn_executable(original);
  std::string name = std::string("timclr ") + c.group + (c.verb[0] ? std::string(" ") + c.verb : "");
  argv[consumed - 1] = name.data();
  return c.run(argc - (consumed - 1), argv + (consumed - 1));
}

}  // namespace

int main(int argc, char** argv) {
  // A file size limit (ulimit -f) must be a write error (status 1, partial files removed), as
  // for a full disk, not death by SIGXFSZ with a partial file left behind.
  std::signal(SIGXFSZ, SIG_IGN);
  // OpenCV's own warnings ("[ WARN:0@0.01] global loadsave.cpp ... imread_(...)") would land in
  // the middle of our error messages, which name the file and the cause themselves.
  // OPENCV_LOG_LEVEL, when set, still decides.
  if (std::getenv("OPENCV_LOG_LEVEL") == nullptr) cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
#if TIMCLR_LEARN_EXECUTABLE
  // libgomp has read its wait policy already; started directly (not through timclr), the process
  // runs again once with the policy in its environment (omp_wait.hpp).
  if (timclr::cli::choose_omp_wait_policy()) {
    std::error_code ec;
    const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (!ec) execv(self.c_str(), argv);  // on failure, go on with libgomp's default
  }
  // Tensor work reuses freed memory instead of page-faulting in fresh mmaps (runtime.hpp).
  timclr::learn::keep_freed_memory();
#endif
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "help")) {
    print_overview(std::cout);
    return argc < 2 ? 2 : 0;
  }
  if (!std::strcmp(argv[1], "--version")) {
    std::cout << "timclr " << timclr::kVersion << "\n";
    return 0;
  }
  const std::string group = argv[1];
  if (argc >= 3 && (!std::strcmp(argv[2], "--help") || !std::strcmp(argv[2], "-h"))) {
    for (const auto& c : commands()) {  // a group with a default verb: its verbs, then its options
      if (group != c.group || c.verb[0]) continue;
      if (!c.run) return run_in_learn_executable(argv);
      print_group(group, std::cout);
      std::cout << "\n" << std::flush;
      return run_command(c, argc, argv, 2, argv);
    }
  }
  if (argc < 3 || !std::strcmp(argv[2], "--help") || !std::strcmp(argv[2], "-h")) {
    if (!print_group(group, argc < 3 ? std::cerr : std::cout)) {
      std::cerr << "timclr: unknown group '" << group << "'" << suggestion(group, "") << "\n\n";
      print_groups(std::cerr);
      return 2;
    }
    return argc < 3 ? 2 : 0;
  }
  const std::string verb = argv[2];
  for (const auto& c : commands()) {
    if (group == c.group && verb == c.verb) return run_command(c, argc, argv, 3, argv);
  }
  if (verb.rfind('-', 0) == 0) {  // options straight after the group: its default verb
    for (const auto& c : commands())
      if (group == c.group && !c.verb[0]) return run_command(c, argc, argv, 2, argv);
  }
  std::cerr << "timclr: unknown command '" << group << " " << verb << "'" << suggestion(group, verb) << "\n\n";
  if (!print_group(group, std::cerr)) print_groups(std::cerr);
  return 2;
}
