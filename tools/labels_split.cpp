// timclr labels split: tag every image split:<name>, group-aware and deterministic.
#include <iostream>

#include "libdata/annotations/operations/operations.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

int labels_split(int argc, char** argv) {
  namespace an = annotations;
  std::string in, ratios, group_by, out, stratify_by;
  long seed = 0;
  po::options_description options("options");
  options.add_options()("dataset", po::value(&in)->required(), "unified dataset JSON")(
      "ratios", po::value(&ratios)->required(), "name=fraction,... e.g. train=0.65,test=0.35")(
      "group-by", po::value(&group_by)->default_value("sequence"), "sequence (groups never straddle) or none")(
      "stratify", "balance boxes per class across splits too")(
      "stratify-by", po::value(&stratify_by)->default_value(""),
      "also balance the categories of these factors, e.g. pose,occlusion,light (see labels stats)")(
      "seed", po::value(&seed)->default_value(0), "random seed")("out", po::value(&out)->required(),
                                                                 "dataset JSON to write");
  po::positional_options_description positional;
  positional.add("dataset", 1);
  auto parsed = parse(argc, argv, "timclr labels split dataset.json --ratios train=0.65,test=0.35 --out OUT", options,
                      positional);
  if (parsed.exit) return parsed.status;
  if (group_by != "sequence" && group_by != "none") {
    std::cerr << "timclr: error: --group-by must be sequence or none\n";
    return 2;
  }
  return guarded([&] {
    an::SplitOptions o;
    o.ratios = an::parse_ratios(ratios);
    o.by_group = group_by == "sequence";
    o.stratify = parsed.vm.count("stratify") > 0;
    for (std::size_t start = 0; start < stratify_by.size();) {
      const std::size_t comma = std::min(stratify_by.find(',', start), stratify_by.size());
      if (comma > start) o.stratify_factors.push_back(stratify_by.substr(start, comma - start));
      start = comma + 1;
    }
    o.seed = static_cast<std::uint64_t>(seed);
    const an::Dataset d = an::split(an::read_dataset(in), o);
    an::write_dataset(out, d);
    std::cout << an::format_counts(an::count_splits(d));
    for (const auto& w : an::split_warnings(d, o)) std::cerr << "timclr labels split: warning: " << w << "\n";
    std::cout << "wrote " << out << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
