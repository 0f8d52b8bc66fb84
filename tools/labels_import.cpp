// timclr labels import: a source dataset tree → the unified dataset.json.
#include <iostream>

#include "libdata/annotations/formats/importer.hpp"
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
      "rgb-dir", po::value(&o.rgb_dir), "RGB image folder (relative to the root), instead of the format's")(
      "depth-dir", po::value(&o.depth_dir), "16-bit depth folder, instead of the format's")(
      "annotations-dir", po::value(&o.annotations_dir), "annotation folder (coco: the JSON file)")(
      "strict", "reject files with boxes outside the image instead of clipping them")(
      "no-check-images", "do not open images (sizes come from the annotation files)");
  auto parsed = parse(argc, argv, "timclr labels import --format F --root DIR --out dataset.json", options);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    o.root = std::filesystem::absolute(root).lexically_normal();
    o.strict = parsed.vm.count("strict") > 0;
    o.check_images = !parsed.vm.count("no-check-images");
    const an::ImportResult r = an::find_importer(format).run(o);
    std::cout << r.report.summary();
    if (r.dataset.images.empty()) {
      std::cerr << "timclr: error: nothing imported from " << root << "; " << out << " not written\n";
      return 1;
    }
    an::write_dataset(out, r.dataset);
    std::cout << "wrote " << out << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
