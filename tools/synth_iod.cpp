// timclr synth iod: a detection fixture in the iod format (options: see synth_ma.cpp).
namespace timclr::cli {

int detection_synth_main(const char* format, int argc, char** argv);  // defined in synth_ma.cpp

int synth_iod(int argc, char** argv) { return detection_synth_main("iod", argc, argv); }

}  // namespace timclr::cli
