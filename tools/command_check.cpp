#include "tools/command_check.hpp"

#include "tools/cli.hpp"
#include "tools/command.hpp"

namespace timclr::cli {

CommandCheck check_command(const std::vector<std::string>& args) {
  CommandCheck out;
  const Command* found = nullptr;
  if (!args.empty())
    for (const auto& k : commands()) {
      if (args[0] != k.group) continue;
      if (args.size() > 1 && args[1] == k.verb) {
        found = &k;
        break;
      }
      if (!k.verb[0] && !found) found = &k;
    }
  if (found == nullptr) {
    out.outcome = CommandCheck::Outcome::no_verb;
    out.error = "no verb 'timclr " + (args.empty() ? std::string() : args[0]) + "'";
    return out;
  }
  out.verb = "timclr " + std::string(found->group) + (found->verb[0] ? " " + std::string(found->verb) : "");
  if (found->run == nullptr) {
    out.outcome = CommandCheck::Outcome::in_learn_executable;
    return out;
  }
  const std::size_t consumed = found->verb[0] ? 2 : 1;
  std::vector<std::string> argv_text = {out.verb};
  argv_text.insert(argv_text.end(), args.begin() + static_cast<long>(consumed), args.end());
  std::vector<char*> argv;
  argv.reserve(argv_text.size() + 1);
  for (auto& a : argv_text) argv.push_back(a.data());
  argv.push_back(nullptr);
  ParseCheck check;
  const int status = found->run(static_cast<int>(argv_text.size()), argv.data());
  if (status != 0 || !check.error().empty()) {
    out.outcome = CommandCheck::Outcome::refused;
    out.error = check.error().empty() ? "exit status " + std::to_string(status) : check.error();
  }
  return out;
}

}  // namespace timclr::cli
