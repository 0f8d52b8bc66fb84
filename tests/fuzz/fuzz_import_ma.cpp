// labels import --format ma: an OpenCV YAML frame annotation of Mobility Aids (opencv_yaml.cpp,
// import_ma.cpp), with an ImageSets list.
#include "tests/fuzz/fuzz_importer.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  timclr::fuzz::import_files("ma", {"Annotations_RGB/seq0_000001.yml", "ImageSets/TestSet1.txt"}, data, size);
  return 0;
}
