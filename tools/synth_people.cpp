// timclr synth people: the hard synthetic RGB-D people set, every factor recorded.
#include <cstdio>
#include <iostream>

#include "libdata/core/error.hpp"
#include "libdata/core/progress.hpp"
#include "libdata/synth/people_synth.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

int synth_people(int argc, char** argv) {
  synth::PeopleSynthOptions o;
  std::string out, size, people, poses, low_gain, low_noise, over_gain, cast;
  po::options_description options("options");
  auto rate = [&](const char* name, double* v, const char* what) {
    options.add_options()(name, po::value(v)->default_value(*v, std::to_string(*v).substr(0, 4)), what);
  };
  options.add_options()("out", po::value(&out)->required(), "output folder (created)")(
      "images", po::value(&o.images)->default_value(100), "number of images")(
      "seed", po::value(&o.seed)->default_value(0), "random seed (same seed, same bytes)")(
      "format", po::value(&o.format)->default_value("ma"), "release format: ma iod voc yolo coco")(
      "size", po::value(&size)->default_value("960x540"), "image size WxH")(
      "threads", po::value(&o.threads)->default_value(0), "worker threads (0 = all cores)")(
      "no-masks", "do not write Masks/ (16-bit instance ids)")("people", po::value(&people)->default_value("1-4"),
                                                               "people per image, A-B");
  rate("furniture-occlusion", &o.furniture_occlusion, "rate per person: furniture placed in front");
  rate("people-occlusion", &o.people_occlusion, "rate per image: another person steps in front of one");
  rate("truncation", &o.truncation, "rate per person: placed across the image border");
  rate("aids", &o.aids, "rate per person: walking frame, crutches, wheelchair or pushing one (MA classes)");
  rate("low-light", &o.low_light, "rate per image: dark RGB with sensor noise");
  rate("over-exposure", &o.over_exposure, "rate per image: over-exposed RGB");
  rate("colour-cast", &o.colour_cast, "rate per image: strong warm / cool / green / magenta cast");
  rate("mannequins", &o.mannequins, "rate per image: a person-like shape that is a flat board in depth");
  rate("posters", &o.posters, "rate per image: a poster of a person on the wall (flat depth)");
  rate("depth-holes", &o.depth_holes, "rate per image: patches without depth readings");
  rate("flying-pixels", &o.flying_pixels, "rate per image: in-between depth values at depth edges");
  rate("range-limit", &o.range_limit, "rate per image: no readings beyond 3.5-4.5 m (and nearer than 0.5 m)");
  rate("quantisation", &o.quantisation, "rate per image: Kinect-v2-like depth steps growing with z^2");
  rate("min-visible", &o.min_visible_fraction, "label a person when this fraction of its silhouette is visible");
  options.add_options()("min-visible-px", po::value(&o.min_visible_px)->default_value(o.min_visible_px),
                        "... and at least this many pixels")(
      "low-light-gain", po::value(&low_gain)->default_value("0.08-0.3"), "range of the low-light gain")(
      "low-light-noise", po::value(&low_noise)->default_value("4-12"), "range of the noise sigma (8-bit levels)")(
      "over-exposure-gain", po::value(&over_gain)->default_value("1.8-3"), "range of the over-exposure gain")(
      "cast-strength", po::value(&cast)->default_value("0.25-0.5"), "range of the colour cast (channel gain 1 +/- s)")(
      "poses", po::value(&poses)->default_value(""),
      "pose weights, e.g. standing=2,walking=2,sitting=1,bending=1,crouching=1,lying=0.5 (the default)");
  auto parsed = parse(argc, argv,
                      "timclr synth people --out DIR --images N [--seed S] [--format ma|iod|voc|yolo|coco] "
                      "[--size WxH] [factor rates]",
                      options);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    o.out = out;
    if (std::sscanf(size.c_str(), "%dx%d", &o.width, &o.height) != 2)
      fail("synth people: --size must be WxH, got '" + size + "'");
    o.write_masks = !parsed.vm.count("no-masks");
    o.people = synth::parse_range(people, "--people");
    o.low_light_gain = synth::parse_range(low_gain, "--low-light-gain");
    o.low_light_noise = synth::parse_range(low_noise, "--low-light-noise");
    o.over_exposure_gain = synth::parse_range(over_gain, "--over-exposure-gain");
    o.cast_strength = synth::parse_range(cast, "--cast-strength");
    o.pose_weights = synth::parse_pose_weights(poses, o.pose_weights);
    Progress terminal;
    o.progress = &terminal;
    const auto truth = synth::generate_people(o);
    std::cout << "wrote " << truth.images.size() << " images, " << truth.annotations.size() << " boxes (" << o.format
              << ", " << o.width << "x" << o.height << ") to " << out << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
