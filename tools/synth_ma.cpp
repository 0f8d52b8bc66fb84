// timclr synth ma: a Mobility Aids tree. Also home of the option handling that the other
// detection-fixture verbs (synth iod / voc / yolo / coco) share.
#include <iostream>

#include "libdata/synth/detection_synth.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

// Shared by synth_{ma,iod,voc,yolo,coco}.cpp: parses --out --images --seed [--full-hd]
// [--no-images] and runs the generator named `format`.
int detection_synth_main(const char* format, int argc, char** argv) {
  namespace an = annotations;
  synth::DetectionSynthOptions o;
  std::string out;
  int seed = 1;
  po::options_description options("options");
  options.add_options()("out", po::value(&out)->required(), "output folder (created)")(
      "images", po::value(&o.images)->default_value(12), "number of frames")("seed", po::value(&seed)->default_value(1),
                                                                             "random seed (same seed, same files)")(
      "max-figures", po::value(&o.max_figures)->default_value(3), "figures per frame cycle through 1..N")(
      "no-images", "write annotation files and lists only (benchmarks; import with --no-check-images)");
  if (std::string(format) == "iod")
    options.add_options()("full-hd", "write Images/ at 1920x1080 instead of ImagesQhd/");
  auto parsed =
      parse(argc, argv, std::string("timclr synth ") + format + " --out DIR [--images N] [--seed S]", options);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    o.out = out;
    o.seed = static_cast<std::uint64_t>(seed);
    o.write_images = !parsed.vm.count("no-images");
    o.full_hd = parsed.vm.count("full-hd") > 0;
    for (const auto& s : synth::detection_synthesizers())
      if (std::string(format) == s.name) {
        const an::Dataset truth = s.run(o);
        std::cout << "wrote " << format << " fixture to " << out << ": " << truth.images.size() << " images, "
                  << truth.annotations.size() << " boxes\n";
        return 0;
      }
    return 1;
  });
}

int synth_ma(int argc, char** argv) { return detection_synth_main("ma", argc, argv); }

}  // namespace timclr::cli
