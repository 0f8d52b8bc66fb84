// sequences index --layout tum: rgb.txt and depth.txt (timestamp, file) of TUM RGB-D, matched
// by time (libdata/sequences/sequence_catalog.cpp). The frames they name are not there.
#include "libdata/sequences/sequence_index.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace timclr;
  const auto root = fuzz::fresh_scratch();
  const auto lists = fuzz::parts(fuzz::text(data, size), 2);
  fuzz::put("walk/rgb.txt", lists[0]);
  fuzz::put("walk/depth.txt", lists[1]);
  sequences::IndexOptions o;
  o.root = root;
  o.layout = "tum";
  o.threads = 1;
  fuzz::refuses_or_reads([&] { sequences::index_sequences(o); });
  return 0;
}
