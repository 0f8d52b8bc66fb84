#include "tools/cli.hpp"

#include <iostream>

#include "libdata/core/error.hpp"

namespace timclr::cli {

Parsed parse(int argc, char** argv, const std::string& usage, po::options_description options,
             const po::positional_options_description& positional) {
  Parsed out;
  options.add_options()("help,h", "show this help");
  try {
    po::store(po::command_line_parser(argc, argv).options(options).positional(positional).run(), out.vm);
    if (out.vm.count("help")) {
      std::cout << "usage: " << usage << "\n\n" << options << "\n";
      out.exit = true;
      return out;
    }
    po::notify(out.vm);
  } catch (const po::error& e) {
    std::cerr << "timclr: error: " << e.what() << "\nusage: " << usage << "\n(try --help)\n";
    out.exit = true;
    out.status = 2;
  }
  return out;
}

int guarded(const std::function<int()>& body) {
  try {
    return body();
  } catch (const DataError& e) {
    std::cerr << "timclr: error: " << e.what() << "\n";
  } catch (const std::exception& e) {
    std::cerr << "timclr: error: " << e.what() << "\n";
  }
  return 1;
}

}  // namespace timclr::cli
