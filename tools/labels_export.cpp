// timclr labels export: unified dataset → COCO JSON or the YOLO layout, optionally one split / test set.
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
                                                                "only images tagged testset:T (e.g. TS2)")(
      "copy-images", "copy the images into DIR/images/ (default: symbolic links to the source files)")(
      "no-images", "coco only: write no images/; file_name resolves against the source root (info.images_root)");
  po::positional_options_description positional;
  positional.add("dataset", 1);
  auto parsed = parse(argc, argv,
                      "timclr labels export dataset.json --format coco|yolo --out DIR [--split S] [--testset T] "
                      "[--copy-images | --no-images]",
                      options, positional);
  if (parsed.exit) return parsed.status;
  if (format != "coco" && format != "yolo") {
    std::cerr << "timclr: error: --format must be coco or yolo\n";
    return 2;
  }
  if (parsed.vm.count("copy-images") && parsed.vm.count("no-images")) {
    std::cerr << "timclr: error: give at most one of --copy-images and --no-images\n";
    return 2;
  }
  if (format == "yolo" && parsed.vm.count("no-images")) {
    std::cerr << "timclr: error: --no-images is for coco; the YOLO layout pairs labels/ with images/\n";
    return 2;
  }
  an::ExportOptions eo;
  if (parsed.vm.count("copy-images")) eo.images = an::ExportOptions::Images::kCopy;
  if (parsed.vm.count("no-images")) eo.images = an::ExportOptions::Images::kNone;
  return guarded([&] {
    an::Dataset d = an::read_dataset(in);
    if (!split.empty() || !testset.empty()) d = an::select(d, split, testset);
    if (format == "coco")
      an::export_coco(d, out, eo);
    else
      an::export_yolo(d, out, eo);
    std::cout << "exported " << d.images.size() << " images, " << d.annotations.size() << " boxes as " << format
              << " to " << out;
    const char* how = eo.images == an::ExportOptions::Images::kCopy ? "copied" : "linked";
    if (format == "yolo")
      std::cout << " (images/ " << how << ", labels/, data.yaml)";
    else if (eo.images == an::ExportOptions::Images::kNone)
      std::cout << " (file_name relative to " << std::filesystem::absolute(d.root).lexically_normal().string() << ")";
    else
      std::cout << " (images/ " << how << "; file_name relative to images/)";
    std::cout << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
