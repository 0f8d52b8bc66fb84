// The image header check every importer, detect and labels shards run before OpenCV decodes a
// file (libdata/core/image_header.hpp): PNG, JPEG, BMP headers and the size limits.
#include "libdata/core/image_header.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace timclr;
  fuzz::fresh_scratch();
  const auto file = fuzz::put("image.png", fuzz::text(data, size));
  fuzz::refuses_or_reads([&] { check_image_header(file, Where(file.string())); });
  return 0;
}
