// labels import --format yolo: classes.txt and a label file (import_yolo.cpp).
#include "tests/fuzz/fuzz_importer.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  timclr::fuzz::import_files("yolo", {"classes.txt", "labels/img_0001.txt"}, data, size);
  return 0;
}
