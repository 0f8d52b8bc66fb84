// timclr learn info: what the linked libtorch can do here, and the device this process (or each
// rank of a launcher's job on this node) would train on.
#include <iostream>

#include "libdata/core/error.hpp"
#include "liblearn/core/runtime.hpp"
#include "tools/cli.hpp"
#include "tools/learn/launch_flags.hpp"
#include "tools/omp_wait.hpp"

namespace timclr::cli {

int learn_info(int argc, char** argv) {
  po::options_description options("options");
  std::string device = "cpu";
  options.add_options()("device", po::value(&device)->default_value("cpu"), "cpu or cuda: the device to place");
  options.add(launch_flags());
  auto parsed = parse(argc, argv, "timclr learn info [--device cpu|cuda] [launch flags]", options);
  if (parsed.exit) return parsed.status;
  const auto info = learn::runtime_info();
  std::cout << "libtorch " << info.torch_version << "\nintra-op threads " << info.intra_op_threads << "\ncuda "
            << (info.cuda_available ? "yes (" + std::to_string(info.cuda_devices) + " devices)" : std::string("no"))
            << "\nhost allocator " << info.allocator << "\nOpenMP wait policy " << omp_wait_policy_description()
            << "\n";
  const auto launch = read_launch(parsed.vm);
  const auto show = [](const learn::dist::RankDevice& d) {
    return d.cuda ? "cuda:" + std::to_string(d.index) : std::string("cpu");
  };
  try {
    const auto mine = learn::dist::rank_device(device, launch.local_rank, info.cuda_devices);
    std::cout << "this process: rank " << launch.rank << " of " << launch.world_size << " (" << launch.source
              << "), local rank " << launch.local_rank << ", --device " << device << " -> " << show(mine) << "\n";
  } catch (const DataError& e) {
    std::cout << "this process: rank " << launch.rank << " of " << launch.world_size << " (" << launch.source
              << "), local rank " << launch.local_rank << ", --device " << device << " -> none: " << e.what() << "\n";
  }
  if (device == "cuda")
    for (int local = 0; local < std::max(1, info.cuda_devices); ++local) {
      try {
        std::cout << "  local rank " << local << " -> "
                  << show(learn::dist::rank_device(device, local, info.cuda_devices)) << "\n";
      } catch (const DataError&) {
        std::cout << "  local rank " << local << " -> no GPU\n";
      }
    }
  return 0;
}

}  // namespace timclr::cli
