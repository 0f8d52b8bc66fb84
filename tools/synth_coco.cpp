// timclr synth coco: a detection fixture in the coco format (options: see synth_ma.cpp).
namespace timclr::cli {

int detection_synth_main(const char* format, int argc, char** argv);  // defined in synth_ma.cpp

int synth_coco(int argc, char** argv) { return detection_synth_main("coco", argc, argv); }

}  // namespace timclr::cli
