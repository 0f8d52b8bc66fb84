// timclr synth ntu: write a synthetic NTU RGB+D tree in the release layout.
#include <cstdio>
#include <iostream>

#include "libdata/core/error.hpp"
#include "libdata/core/progress.hpp"

#include "libdata/ntu/sample_id.hpp"
#include "libdata/synth/ntu_synth.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

namespace {

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> items;
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    if (comma > start) items.push_back(text.substr(start, comma - start));
    start = comma + 1;
  }
  return items;
}

}  // namespace

int synth_ntu(int argc, char** argv) {
  po::options_description options("options");
  std::string out, size, defects, depth, ids;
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
      "depth", po::value(&depth)->default_value("both"),
      "depth releases to write: both, masked (nturgb+d_depth_masked) or full (nturgb+d_depth, the whole room)")(
      "ntu120", po::bool_switch(&o.ntu120), "draw ids over NTU-120 (S001-S032, P001-P106, A001-A120)")(
      "ids", po::value(&ids)->default_value(""),
      "comma-separated sample ids to write instead (e.g. S003C001P007R001A008,S003C002P007R001A008)")(
      "threads", po::value(&o.threads)->default_value(0), "worker threads (0 = all cores)");
  auto parsed = parse(
      argc, argv, "timclr synth ntu --out DIR [--samples N] [--frames F] [--size WxH] [--seed S] [--defects LIST|all]",
      options);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    o.out = out;
    if (std::sscanf(size.c_str(), "%dx%d", &o.width, &o.height) != 2)
      fail("synth ntu: --size must be WxH, got '" + size + "'");
    if (depth != "both" && depth != "masked" && depth != "full")
      fail("synth ntu: --depth must be both, masked or full, got '" + depth + "'");
    o.write_masked = depth != "full";
    o.write_full = depth != "masked";
    for (const auto& text : split_list(ids)) {
      const auto id = ntu::SampleId::parse(text);
      if (!id) fail("synth ntu: --ids: '" + text + "' is not a sample id SsssCcccPpppRrrrAaaa");
      o.ids.push_back(*id);
    }
    if (!o.ids.empty() && parsed.vm["samples"].defaulted()) o.samples = static_cast<int>(o.ids.size());
    if (defects == "all") {
      o.defects = synth::planted::all();
    } else {
      o.defects = split_list(defects);
    }
    // Sample 0 stays clean and each defect takes a sample of its own: at the default count,
    // make room instead of failing (an explicit --samples that is too small still fails).
    const int needed = static_cast<int>(o.defects.size()) + 1;
    if (parsed.vm["samples"].defaulted() && o.ids.empty() && o.samples < needed) {
      std::cout << "note: " << o.defects.size() << " defects: writing " << needed << " samples instead of the default "
                << o.samples << " (one clean sample + one per defect)\n";
      o.samples = needed;
    }
    Progress terminal;
    o.progress = &terminal;
    const auto result = synth::generate_ntu(o);
    std::cout << "wrote " << result.samples.size() << " samples (" << o.frames << " frames, " << o.width << "x"
              << o.height << ", depth " << depth << ") to " << out << "\n";
    for (const auto& s : result.samples)
      if (!s.defects.empty()) std::cout << "  " << s.id.str() << ": " << s.defects.front() << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
