// labels import --format voc: Pascal VOC XML (voc_xml.cpp, import_voc.cpp), with an ImageSets list.
#include "tests/fuzz/fuzz_importer.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  timclr::fuzz::import_files("voc", {"Annotations/img_0001.xml", "ImageSets/TestSet1.txt"}, data, size);
  return 0;
}
