// Detection shards as finetune and eval open them (libdata/shards/detection_shard_reader.hpp):
// the manifest and one HDF5 shard (det-00000.h5) from the input's two parts, every image read,
// and the detection-shard verifier.
#include "libdata/shards/detection_shard_reader.hpp"
#include "libdata/shards/detection_shard_writer.hpp"
#include "tests/fuzz/fuzz_hdf5.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace timclr;
  const auto dir = fuzz::fresh_scratch();
  const auto files = fuzz::parts(fuzz::text(data, size), 2);
  fuzz::put("manifest.json", files[0]);
  fuzz::put("det-00000.h5", files[1]);
  fuzz::refuses_or_reads([&] {
    const shards::DetectionShardReader reader(dir);
    for (std::size_t i = 0; i < reader.size() && i < 64; ++i) reader.read(i);
  });
  fuzz::refuses_or_reads([&] { shards::verify_detection_shards(dir); });
  timclr::fuzz::expect_no_open_hdf5_objects();
  return 0;
}
