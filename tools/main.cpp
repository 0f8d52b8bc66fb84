// `timclr <group> <verb> [options]`: dispatch to the registered verb.
#include <cstring>
#include <iostream>
#include <string>

#include "libdata/core/version.hpp"
#include "tools/command.hpp"

namespace {

using timclr::cli::commands;
using timclr::cli::groups;

void print_overview(std::ostream& out) {
  out << "timclr " << timclr::kVersion << ": RGB-D person detection (TimCLR pretraining, MYOLOv4)\n\n"
      << "usage: timclr <group> <verb> [options]\n"
      << "       timclr <group> --help      verbs of a group\n"
      << "       timclr <group> <verb> --help\n"
      << "       timclr --version\n\ngroups:\n";
  for (const auto& g : groups())
    out << "  " << g.name << std::string(10 - std::strlen(g.name), ' ') << g.summary << "\n";
}

bool print_group(const std::string& group, std::ostream& out) {
  bool any = false;
  for (const auto& c : commands()) {
    if (group != c.group) continue;
    if (!any) out << "usage: timclr " << group << " <verb> [options]\n\nverbs:\n";
    any = true;
    out << "  " << c.verb << std::string(c.verb[0] && std::strlen(c.verb) < 12 ? 12 - std::strlen(c.verb) : 1, ' ')
        << c.summary << "\n";
  }
  return any;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "help")) {
    print_overview(std::cout);
    return argc < 2 ? 2 : 0;
  }
  if (!std::strcmp(argv[1], "--version")) {
    std::cout << "timclr " << timclr::kVersion << "\n";
    return 0;
  }
  const std::string group = argv[1];
  if (argc < 3 || !std::strcmp(argv[2], "--help") || !std::strcmp(argv[2], "-h")) {
    if (!print_group(group, argc < 3 ? std::cerr : std::cout)) {
      std::cerr << "timclr: unknown group '" << group << "' (see timclr --help)\n";
      return 2;
    }
    return argc < 3 ? 2 : 0;
  }
  const std::string verb = argv[2];
  for (const auto& c : commands()) {
    if (group == c.group && verb == c.verb) {
      std::string name = "timclr " + group + " " + verb;
      argv[2] = name.data();
      return c.run(argc - 2, argv + 2);
    }
  }
  std::cerr << "timclr: unknown command '" << group << " " << verb << "'\n";
  print_group(group, std::cerr);
  return 2;
}
