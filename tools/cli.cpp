#include "tools/cli.hpp"

#include <algorithm>
#include <iostream>
#include <regex>
#include <set>
#include <vector>

#include "libdata/core/error.hpp"
#include "libdata/core/suggest.hpp"

namespace timclr::cli {

namespace {

// The synopsis as written, plus every flag it does not name yet ("[--seed ARG]"), so that the
// usage line printed with --help and with an error always lists every option. They join the
// first line (the main form): later lines are other forms ("--list-learners") they are not for.
std::string full_usage(const std::string& usage, const po::options_description& options,
                       const po::positional_options_description& positional) {
  std::set<std::string> positional_names;
  for (unsigned k = 0; k < std::min(positional.max_total_count(), 16u); ++k)
    positional_names.insert(positional.name_for_position(k));
  const auto line_end = usage.find('\n');
  std::string out = usage.substr(0, line_end);
  for (const auto& o : options.options()) {
    const std::string& name = o->long_name();
    if (name == "help" || name.empty() || positional_names.count(name)) continue;
    const std::regex named("--" + name + "([^a-z0-9-]|$)");
    if (std::regex_search(usage, named)) continue;
    const std::string flag = "--" + name;
    const auto& value = o->semantic();
    const std::string arg = value->max_tokens() > 0 ? " ARG" : "";
    out += value->is_required() ? " " + flag + arg : " [" + flag + arg + "]";
  }
  return line_end == std::string::npos ? out : out + usage.substr(line_end);
}

// " (did you mean '--format'?)" for an unknown "--fromat".
std::string flag_hint(const std::string& typed, const po::options_description& options) {
  std::string name = typed;
  name.erase(0, name.find_first_not_of('-'));
  name = name.substr(0, name.find('='));
  std::vector<std::string> flags;
  for (const auto& o : options.options())
    if (!o->long_name().empty()) flags.push_back(o->long_name());
  return did_you_mean(nearest(name, flags), "--");
}

}  // namespace

namespace {

thread_local ParseCheck* active_check = nullptr;

}  // namespace

ParseCheck::ParseCheck() : previous_(active_check) { active_check = this; }
ParseCheck::~ParseCheck() { active_check = previous_; }

bool ParseCheck::record(const std::string& message) {
  if (!active_check) return false;
  active_check->error_ = message;
  return true;
}

Parsed parse(int argc, char** argv, const std::string& usage, po::options_description options,
             const po::positional_options_description& positional) {
  Parsed out;
  options.add_options()("help,h", "show this help");
  const std::string synopsis = full_usage(usage, options, positional);
  std::string error;
  bool refused_value = false;  // a declared option's value: status 1, as the verb itself would give
  try {
    po::store(po::command_line_parser(argc, argv).options(options).positional(positional).run(), out.vm);
    if (out.vm.count("help") && !active_check) {
      std::cout << "usage: " << synopsis << "\n\n" << options << "\n";
      out.exit = true;
      return out;
    }
    po::notify(out.vm);
  } catch (const po::unknown_option& e) {
    error = e.what() + flag_hint(e.get_option_name(), options);
  } catch (const po::error& e) {
    error = e.what();
  } catch (const DataError& e) {  // a declared option's value (declared_options.cpp's notifier)
    error = e.what();
    refused_value = true;
  }
  if (ParseCheck::record(error)) {  // checked, not run
    out.exit = true;
    out.status = error.empty() ? 0 : refused_value ? 1 : 2;
    return out;
  }
  if (refused_value) {
    std::cerr << "timclr: error: " << error << "\n";
    out.exit = true;
    out.status = 1;
  } else if (!error.empty()) {
    std::cerr << "timclr: error: " << error << "\nusage: " << synopsis << "\n(try --help)\n";
    out.exit = true;
    out.status = 2;
  }
  return out;
}

int guarded(const std::function<int()>& body) {
  try {
    return body();
  } catch (const DataError& e) {
    if (!ParseCheck::record(e.what())) std::cerr << "timclr: error: " << e.what() << "\n";
  } catch (const std::exception& e) {
    // libtorch's errors carry a C++ backtrace after their message: the message is what helps.
    std::string what = e.what();
    const auto trace = what.find("\nException raised from");
    if (!ParseCheck::record(what.substr(0, trace))) std::cerr << "timclr: error: " << what.substr(0, trace) << "\n";
  }
  return 1;
}

}  // namespace timclr::cli
