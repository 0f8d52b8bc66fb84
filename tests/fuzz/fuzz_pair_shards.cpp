// A pair cache as pretrain, pretrain eval and shards verify open it (libdata/shards/): the
// manifest and one HDF5 shard (shard-00000.h5) from the input's two parts, read through the
// reader (every pair) and checked by verify_cache, which also computes the digests.
#include "libdata/shards/shard_reader.hpp"
#include "tests/fuzz/fuzz_hdf5.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace timclr;
  const auto dir = fuzz::fresh_scratch();
  const auto files = fuzz::parts(fuzz::text(data, size), 2);
  fuzz::put("manifest.json", files[0]);
  fuzz::put("shard-00000.h5", files[1]);
  fuzz::refuses_or_reads([&] {
    const shards::ShardReader reader(dir);
    for (std::size_t i = 0; i < reader.size() && i < 64; ++i) reader.read(i);
  });
  fuzz::refuses_or_reads([&] { shards::verify_cache(dir); });
  timclr::fuzz::expect_no_open_hdf5_objects();
  return 0;
}
