// NTU RGB+D .skeleton text (libdata/ntu/skeleton.hpp), as ntu index and ntu register read it.
#include "libdata/ntu/skeleton.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace timclr;
  fuzz::refuses_or_reads([&] { ntu::parse_skeleton(fuzz::text(data, size), "S001C001P001R001A001"); });
  fuzz::fresh_scratch();
  const auto file = fuzz::put("S001C001P001R001A001.skeleton", fuzz::text(data, size));
  fuzz::refuses_or_reads([&] { ntu::read_skeleton_frame_count(file); });
  return 0;
}
