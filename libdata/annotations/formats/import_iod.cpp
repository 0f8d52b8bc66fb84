// Importer: InOutDoor People (IOD). Same YAML as MA, but coordinates are full-HD pixels whatever
// images pair with them, so boxes are rescaled to the paired image (schemas/source-formats.md "InOutDoor").
#include "libdata/annotations/formats/import_common.hpp"
#include "libdata/annotations/formats/import_frames.hpp"

namespace timclr::annotations {

ImportResult import_iod(const ImportOptions& options) {
  import_detail::FrameFormat f;
  f.name = "iod";
  f.rgb_dirs = {"Images", "ImagesQhd"};
  f.depth_dir = "Depth";
  f.jet_dir_for_rgb = {{"Images", "DepthJet"}, {"ImagesQhd", "DepthJetQhd"}};
  f.annotation_dirs = {"Annotations"};
  f.classes = {"person"};
  f.full_hd_coordinates = true;
  f.size_of_rgb_dir = {{"Images", {1920, 1080}}, {"ImagesQhd", {960, 540}}};
  // seq0.txt .. seq3.txt name the recording sequences; train.txt / test.txt become tags.
  f.list_tag = [](const std::string& list) { return (list.compare(0, 3, "seq") == 0 ? "group:" : "imageset:") + list; };
  return import_detail::import_frames(options, f);
}

}  // namespace timclr::annotations
