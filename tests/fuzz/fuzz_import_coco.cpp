// labels import --format coco: annotations.json (libdata/annotations/formats/import_coco.cpp).
#include "tests/fuzz/fuzz_importer.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  timclr::fuzz::import_files("coco", {"annotations.json"}, data, size);
  return 0;
}
