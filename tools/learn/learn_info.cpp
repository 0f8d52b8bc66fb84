// timclr learn info: what the linked libtorch can do here.
#include <iostream>

#include "liblearn/core/runtime.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

int learn_info(int argc, char** argv) {
  auto parsed = parse(argc, argv, "timclr learn info", po::options_description("options"));
  if (parsed.exit) return parsed.status;
  const auto info = learn::runtime_info();
  std::cout << "libtorch " << info.torch_version << "\nintra-op threads " << info.intra_op_threads << "\ncuda "
            << (info.cuda_available ? "yes (" + std::to_string(info.cuda_devices) + " devices)" : std::string("no"))
            << "\n";
  return 0;
}

}  // namespace timclr::cli
