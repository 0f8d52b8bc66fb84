// timclr synth ntu: write a synthetic NTU RGB+D tree in the release layout.
#include <cstdio>
#include <iostream>

#include "libdata/core/error.hpp"
#include "libdata/core/progress.hpp"

#include "libdata/synth/ntu_synth.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

int synth_ntu(int argc, char** argv) {
  po::options_description options("options");
  std::string out, size, defects;
  synth::NtuSynthOptions o;
  options.add_options()("out", po::value(&out)->required(), "output root (created)")(
      "samples", po::value(&o.samples)->default_value(6),
      "number of samples (raised to defects + 1 when --defects needs more and --samples is not given)")(
      "frames", po::value(&o.frames)->default_value(80), "frames per sample")(
      "size", po::value(&size)->default_value("1920x1080"),
      "RGB video size WxH (smaller sizes scale the full-HD frame)")("seed", po::value(&o.seed)->default_value(0),
                                                                    "random seed")(
      "defects", po::value(&defects)->default_value(""),
      "comma-separated defects to plant, one sample each: missing-skeleton, empty-skeleton-frames, "
      "more-than-2-bodies, frame-count-mismatch, truncated-video, unreadable-video, missing-depth-frame; "
      "'all' plants every one")("codec", po::value(&o.codec)->default_value("mpeg4"), "libavcodec encoder")(
      "threads", po::value(&o.threads)->default_value(0), "worker threads (0 = all cores)");
  auto parsed = parse(
      argc, argv, "timclr synth ntu --out DIR [--samples N] [--frames F] [--size WxH] [--seed S] [--defects LIST|all]",
      options);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    o.out = out;
    if (std::sscanf(size.c_str(), "%dx%d", &o.width, &o.height) != 2)
      fail("synth ntu: --size must be WxH, got '" + size + "'");
    if (defects == "all") {
      o.defects = synth::planted::all();
    } else {
      std::size_t start = 0;
      while (start < defects.size()) {
        const std::size_t comma = std::min(defects.find(',', start), defects.size());
        if (comma > start) o.defects.push_back(defects.substr(start, comma - start));
        start = comma + 1;
      }
    }
    // Sample 0 stays clean and each defect takes a sample of its own: at the default count,
    // make room instead of failing (an explicit --samples that is too small still fails).
    const int needed = static_cast<int>(o.defects.size()) + 1;
    if (parsed.vm["samples"].defaulted() && o.samples < needed) {
      std::cout << "note: " << o.defects.size() << " defects: writing " << needed << " samples instead of the default "
                << o.samples << " (one clean sample + one per defect)\n";
      o.samples = needed;
    }
    Progress terminal;
    o.progress = &terminal;
    const auto result = synth::generate_ntu(o);
    std::cout << "wrote " << result.samples.size() << " samples (" << o.frames << " frames, " << o.width << "x"
              << o.height << ") to " << out << "\n";
    for (const auto& s : result.samples)
      if (!s.defects.empty()) std::cout << "  " << s.id.str() << ": " << s.defects.front() << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
