// timclr synth sequences: write synthetic non-NTU RGB-D sequences in one of the layouts that
// `timclr sequences index` reads.
#include <cstdio>
#include <iostream>

#include "libdata/core/error.hpp"
#include "libdata/synth/sequence_synth.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

int synth_sequences(int argc, char** argv) {
  po::options_description options("options");
  std::string out, size, depth_size;
  synth::SequenceSynthOptions o;
  options.add_options()("out", po::value(&out)->required(), "output folder (created)")(
      "layout", po::value(&o.layout)->default_value("frames"), "frames, video or tum")(
      "sequences", po::value(&o.sequences)->default_value(3), "number of sequences")(
      "frames", po::value(&o.frames)->default_value(80), "frames per sequence (30 per second)")(
      "size", po::value(&size)->default_value("640x360"), "RGB size WxH")(
      "depth-size", po::value(&depth_size)->default_value(""), "registered depth size WxH (default: the RGB's)")(
      "seed", po::value(&o.seed)->default_value(0), "random seed");
  auto parsed = parse(argc, argv,
                      "timclr synth sequences --out DIR [--layout frames|video|tum] [--sequences 3] [--frames 80] "
                      "[--size 640x360]",
                      options);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    o.out = out;
    if (std::sscanf(size.c_str(), "%dx%d", &o.rgb_size.width, &o.rgb_size.height) != 2)
      fail("synth sequences: --size must be WxH, got '" + size + "'");
    if (!depth_size.empty() && std::sscanf(depth_size.c_str(), "%dx%d", &o.depth_size.width, &o.depth_size.height) != 2)
      fail("synth sequences: --depth-size must be WxH, got '" + depth_size + "'");
    const auto names = synth::generate_sequences(o);
    std::cout << "wrote " << names.size() << " sequences (" << o.layout << " layout, " << o.frames << " frames, "
              << o.rgb_size.width << "x" << o.rgb_size.height << ") to " << out << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
