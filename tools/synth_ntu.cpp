#include "tools/cli.hpp"
namespace timclr::cli {
int synth_ntu(int, char**) { return 1; }
}  // namespace timclr::cli
