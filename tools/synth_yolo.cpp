// timclr synth yolo: a detection fixture in the yolo format (options: see synth_ma.cpp).
namespace timclr::cli {

int detection_synth_main(const char* format, int argc, char** argv);  // defined in synth_ma.cpp

int synth_yolo(int argc, char** argv) { return detection_synth_main("yolo", argc, argv); }

}  // namespace timclr::cli
