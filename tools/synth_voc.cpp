// timclr synth voc: a detection fixture in the voc format (options: see synth_ma.cpp).
namespace timclr::cli {

int detection_synth_main(const char* format, int argc, char** argv);  // defined in synth_ma.cpp

int synth_voc(int argc, char** argv) { return detection_synth_main("voc", argc, argv); }

}  // namespace timclr::cli
