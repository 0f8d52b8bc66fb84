// timclr labels import: a source dataset tree → the unified dataset.json.
#include <iostream>

#include "libdata/annotations/formats/importer.hpp"
#include "libdata/annotations/operations/operations.hpp"
#include "libdata/core/error.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

int labels_import(int argc, char** argv) {
  namespace an = annotations;
  std::string format, root, out;
  an::ImportOptions o;
  std::string formats;
  for (const auto& i : an::importers()) formats += std::string(formats.empty() ? "" : ", ") + i.name;
  po::options_description options("options");
  options.add_options()("format", po::value(&format)->required(), ("source format: " + formats).c_str())(
      "root", po::value(&root)->required(), "dataset root; every path must stay inside it")(
      "out", po::value(&out)->required(), "unified dataset JSON to write")(
      "rgb-dir", po::value(&o.rgb_dir),
      "RGB image folder (relative to the root), instead of the format's; '.' when the annotations' file "
      "names carry their folder (COCO file_name \"images/x.png\")")(
      "depth-dir", po::value(&o.depth_dir), "16-bit depth folder (relative to the root), instead of the format's")(
      "annotations-dir", po::value(&o.annotations_dir),
      "annotation folder (relative to the root, or absolute), instead of the format's")(
      "annotations", po::value<std::string>(),
      "coco: the JSON file (relative to the root, or absolute), instead of ROOT/annotations.json")(
      "strict", "reject files with boxes outside the image instead of clipping them")(
      "no-check-images", "do not open images (sizes come from the annotation files)");
  std::string layouts = "default layout under --root, per format:\n";
  for (const auto& i : an::importers()) layouts += "  " + std::string(i.name) + ": " + i.layout + "\n";
  layouts +=
      "groups (which images a split keeps together): a COCO image's `sequence`, else its file name up to a last "
      "'_<digits>' (kitchen_0001.png -> kitchen)";
  po::options_description layout_text(layouts);
  options.add(layout_text);
  auto parsed = parse(argc, argv, "timclr labels import --format F --root DIR --out dataset.json", options);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    if (parsed.vm.count("annotations")) {
      if (format != "coco") fail("--annotations names a COCO file; for " + format + " use --annotations-dir");
      if (!o.annotations_dir.empty()) fail("give --annotations or --annotations-dir, not both");
      o.annotations_dir = parsed.vm["annotations"].as<std::string>();
    }
    o.root = std::filesystem::absolute(root).lexically_normal();
    o.strict = parsed.vm.count("strict") > 0;
    o.check_images = !parsed.vm.count("no-check-images");
    const an::ImportResult r = an::find_importer(format).run(o);
    std::cout << r.report.summary();
    if (r.dataset.images.empty()) {
      std::cerr << "timclr: error: nothing imported from " << root << "; " << out << " not written\n";
      return 1;
    }
    std::cout << an::group_report(r.dataset);
    an::write_dataset(out, r.dataset);
    std::cout << "wrote " << out << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
