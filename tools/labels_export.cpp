// timclr labels export: unified dataset → one of the exporters' layouts, optionally one split / test set.
#include <iostream>

#include "libdata/annotations/formats/exporter.hpp"
#include "libdata/annotations/operations/operations.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

namespace {

std::string format_help() {
  std::string help = "one of:";
  for (const auto& e : annotations::exporters()) help += std::string("\n  ") + e.name + ": " + e.summary;
  return help;
}

// The formats that can export without images/, for the --no-images error.
std::string formats_without_images() {
  std::string names;
  for (const auto& e : annotations::exporters())
    if (!e.needs_images) names += (names.empty() ? "" : ", ") + std::string(e.name);
  return names;
}

}  // namespace

int labels_export(int argc, char** argv) {
  namespace an = annotations;
  std::string in, format, out, split, testset;
  const std::string help = format_help(), without_images = formats_without_images();
  const std::string no_images_help =
      without_images + " only: write no images/; file_name resolves against the source root (info.images_root)";
  po::options_description options("options");
  options.add_options()("dataset", po::value(&in)->required(), "unified dataset JSON")(
      "format", po::value(&format)->required(), help.c_str())("out", po::value(&out)->required(), "output folder")(
      "split", po::value(&split), "only images tagged split:S")("testset", po::value(&testset),
                                                                "only images tagged testset:T (e.g. TS2)")(
      "copy-images", "copy the images into DIR/images/ (default: symbolic links to the source files)")(
      "no-images", no_images_help.c_str());
  po::positional_options_description positional;
  positional.add("dataset", 1);
  auto parsed = parse(argc, argv,
                      "timclr labels export dataset.json --format " + an::exporter_names("|") +
                          " --out DIR [--split S] [--testset T] [--copy-images | --no-images]",
                      options, positional);
  if (parsed.exit) return parsed.status;
  const an::Exporter* exporter = an::find_exporter(format);
  if (!exporter) {
    std::cerr << "timclr: error: --format must be one of " << an::exporter_names() << " (not '" << format << "')\n";
    return 2;
  }
  if (parsed.vm.count("copy-images") && parsed.vm.count("no-images")) {
    std::cerr << "timclr: error: give at most one of --copy-images and --no-images\n";
    return 2;
  }
  if (exporter->needs_images && parsed.vm.count("no-images")) {
    std::cerr << "timclr: error: --no-images is for " << without_images << "; " << exporter->needs_images << "\n";
    return 2;
  }
  an::ExportOptions eo;
  if (parsed.vm.count("copy-images")) eo.images = an::ExportOptions::Images::kCopy;
  if (parsed.vm.count("no-images")) eo.images = an::ExportOptions::Images::kNone;
  return guarded([&] {
    an::Dataset d = an::read_dataset(in);
    if (!split.empty() || !testset.empty()) d = an::select(d, split, testset);
    const std::string wrote = exporter->run(d, out, eo);
    std::cout << "exported " << d.images.size() << " images, " << d.annotations.size() << " boxes as " << format
              << " to " << out << " (" << wrote << ")\n";
    return 0;
  });
}

}  // namespace timclr::cli
