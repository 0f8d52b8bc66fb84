// timclr sequences index: catalog RGB-D sequences of any layout (frame folders, videos, TUM
// RGB-D) for `timclr pairs build --sequences`.
#include <iostream>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/progress.hpp"
#include "libdata/sequences/sequence_index.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

int sequences_index(int argc, char** argv) {
  sequences::IndexOptions o;
  std::string root, out, registration, intrinsics;
  po::options_description options("options");
  options.add_options()("root", po::value(&root)->required(), "folder holding the sequences")(
      "layout", po::value(&o.layout)->default_value("frames"),
      "frames (a folder of RGB + depth frames per sequence), video (an RGB video + depth frames), tum (TUM "
      "RGB-D: rgb.txt, depth.txt)")(
      "rgb", po::value(&o.rgb_glob),
      ("RGB glob (frames: in a sequence folder, default '" + sequences::default_rgb_glob("frames") +
       "'; video: under the root, default '" + sequences::default_rgb_glob("video") + "')")
          .c_str())(
      "depth", po::value(&o.depth_glob),
      ("depth PNG glob (frames: default '" + sequences::default_depth_glob("frames") + "'; video: default '" +
       sequences::default_depth_glob("video") + "', {dir} = the video's folder, {stem} = its name less _rgb)")
          .c_str())("depth-scale", po::value(&o.depth_scale_mm)->default_value(0, "0"),
                    "millimetres per depth unit (0 = the layout's: 1, TUM 0.2 for its 5000 units per metre)")(
      "registered", po::bool_switch(&o.registered), "depth is already on the RGB grid (any size, same aspect)")(
      "registration", po::value(&registration),
      "JSON {\"depth_to_rgb\": [[a, b, c], [d, e, f]]}: depth pixels to RGB pixels")(
      "intrinsics", po::value(&intrinsics),
      "JSON {\"rgb\": {fx, fy, cx, cy}, \"depth\": {fx, fy, cx, cy}}: the map of two pinhole cameras side by side")(
      "max-time-difference", po::value(&o.max_time_difference)->default_value(0.02, "0.02"),
      "tum: seconds between an RGB and its depth stamp")("threads", po::value(&o.threads)->default_value(0),
                                                         "worker threads (0 = all cores)")(
      "out", po::value(&out)->default_value("sequences.json"), "catalog file to write");
  auto parsed = parse(argc, argv,
                      "timclr sequences index --root DIR [--layout frames|video|tum] [--rgb GLOB] [--depth GLOB] "
                      "[--depth-scale 0] [--registered | --registration FILE | --intrinsics FILE] "
                      "[--out sequences.json]",
                      options);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    o.root = root;
    o.registration_file = registration;
    o.intrinsics_file = intrinsics;
    Progress terminal;
    o.progress = &terminal;
    const auto catalog = sequences::index_sequences(o);
    long frames = 0;
    for (const auto& s : catalog.sequences) {
      frames += s.frames;
      std::cout << s.name << ": " << s.frames << " frames, RGB " << s.rgb_size.width << "x" << s.rgb_size.height
                << (s.rgb_video.empty() ? " frames" : " video") << ", depth " << s.depth_size.width << "x"
                << s.depth_size.height << "\n";
      for (const auto& n : s.notes) std::cout << "  note: " << n << "\n";
    }
    for (const auto& k : catalog.skipped) std::cout << "skipped " << k.path << ": " << k.reason << "\n";
    std::cout << catalog.sequences.size() << " sequences, " << frames << " RGB-D frames (" << catalog.layout
              << " layout; depth x" << catalog.depth_scale_mm << " mm; registration " << catalog.registration.kind
              << " from " << catalog.registration.from << "), " << catalog.skipped.size() << " skipped\n";
    if (catalog.sequences.empty()) {
      std::cerr << "timclr: error: " << root << ": no usable sequence (" << catalog.skipped.size()
                << " skipped, reasons above; the layouts and globs: timclr sequences index --help, "
                   "schemas/sequences.md)\n";
      return 1;
    }
    write_json_atomic(out, catalog.to_json());
    std::cout << "wrote " << out << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
