// labels import --format iod: InOutDoor's OpenCV YAML in full-HD pixels and a sequence list
// (opencv_yaml.cpp, import_iod.cpp). USAR comes as VOC XML (fuzz_import_voc).
#include "tests/fuzz/fuzz_importer.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  timclr::fuzz::import_files("iod", {"Annotations/seq0_0001.yml", "ImageSets/seq0.txt"}, data, size);
  return 0;
}
