// The one table of subcommands. Adding a verb = one file tools/<group>_<verb>.cpp defining
// `int <group>_<verb>(int, char**)` + one declaration and one row here.
#include "tools/command.hpp"

namespace timclr::cli {

int synth_ntu(int, char**);
#ifdef TIMCLR_HAS_LEARN
int learn_info(int, char**);
#endif

const std::vector<Group>& groups() {
  static const std::vector<Group> table = {
      {"synth", "generate synthetic datasets in the exact release formats"},
      {"ntu", "NTU RGB+D: catalog, splits, RGB-depth registration"},
      {"video", "inspect what the decoder sees"},
      {"pairs", "build pair-shard caches for TimCLR"},
      {"shards", "verify, inspect and preview shard caches"},
      {"labels", "import, relabel, split and export detection datasets"},
      {"learn", "training runtime (libtorch)"},
  };
  return table;
}

const std::vector<Command>& commands() {
  static const std::vector<Command> table = {
      {"synth", "ntu", "write a synthetic NTU RGB+D tree (RGB video, 16-bit depth, skeletons)", synth_ntu},
#ifdef TIMCLR_HAS_LEARN
      {"learn", "info", "libtorch version, threads and devices", learn_info},
#endif
  };
  return table;
}

}  // namespace timclr::cli
