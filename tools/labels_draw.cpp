// timclr labels draw: a contact sheet of boxes on RGB and colour-mapped depth.
#include <iostream>

#include "libdata/annotations/contact_sheet.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

int labels_draw(int argc, char** argv) {
  std::string in, out, color_by;
  int images = 16;
  po::options_description options("options");
  options.add_options()("dataset", po::value(&in)->required(), "unified dataset JSON")(
      "images", po::value(&images)->default_value(16), "how many images (spread over the dataset)")(
      "out", po::value(&out)->required(), "PNG to write")(
      "color-by", po::value(&color_by)->default_value(""),
      "colour boxes by a factor (pose, aid, occlusion, visible, light, ...; see labels stats) and caption tiles");
  po::positional_options_description positional;
  positional.add("dataset", 1);
  auto parsed = parse(argc, argv, "timclr labels draw dataset.json [--images 16] --out sheet.png", options, positional);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    const annotations::Dataset d = annotations::read_dataset(in);
    const auto sheet = annotations::contact_sheet(d, images, 320, color_by);
    annotations::write_contact_sheet(out, sheet);
    std::cout << "wrote " << out << " (" << sheet.cols << "x" << sheet.rows << ")";
    if (images > static_cast<int>(d.images.size()))
      std::cout << ": all " << d.images.size() << " images of the dataset (--images asked for " << images << ")";
    std::cout << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
