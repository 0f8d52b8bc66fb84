// timclr labels export: unified dataset → COCO JSON or YOLO txt, optionally one split / test set.
#include <iostream>

#include "libdata/annotations/exporter.hpp"
#include "libdata/annotations/operations.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

int labels_export(int argc, char** argv) {
  namespace an = annotations;
  std::string in, format, out, split, testset;
  po::options_description options("options");
  options.add_options()("dataset", po::value(&in)->required(), "unified dataset JSON")(
      "format", po::value(&format)->required(), "coco or yolo")("out", po::value(&out)->required(), "output folder")(
      "split", po::value(&split), "only images tagged split:S")("testset", po::value(&testset),
                                                                "only images tagged testset:T (e.g. TS2)");
  po::positional_options_description positional;
  positional.add("dataset", 1);
  auto parsed =
      parse(argc, argv, "timclr labels export dataset.json --format coco|yolo --out DIR", options, positional);
  if (parsed.exit) return parsed.status;
  if (format != "coco" && format != "yolo") {
    std::cerr << "timclr: error: --format must be coco or yolo\n";
    return 2;
  }
  return guarded([&] {
    an::Dataset d = an::read_dataset(in);
    if (!split.empty() || !testset.empty()) d = an::select(d, split, testset);
    if (format == "coco")
      an::export_coco(d, out);
    else
      an::export_yolo(d, out);
    std::cout << "exported " << d.images.size() << " images, " << d.annotations.size() << " boxes as " << format
              << " to " << out << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
