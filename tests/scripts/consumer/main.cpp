// Uses libdata from an installed timclr: parses a sample id and prints the nominal registration.
#include <cstdio>

#include "libdata/core/version.hpp"
#include "libdata/ntu/sample_id.hpp"
#include "libdata/registration/depth_to_color.hpp"

int main() {
  const auto id = timclr::ntu::SampleId::parse("S001C002P003R002A013");
  if (!id) return 1;
  const auto p = timclr::registration::default_map().apply({256, 212});
  std::printf("timclr %s %s %.1f %.1f\n", timclr::kVersion, id->setup_camera().c_str(), p.x, p.y);
  return 0;
}
