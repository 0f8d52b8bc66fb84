// Importer: Mobility Aids (MA), OpenCV YAML per frame (schemas/source-formats.md "Mobility Aids").
#include "libdata/annotations/formats/import_common.hpp"
#include "libdata/annotations/formats/import_frames.hpp"

namespace timclr::annotations {

ImportResult import_ma(const ImportOptions& options) {
  import_detail::FrameFormat f;
  f.name = "ma";
  f.rgb_dirs = {"Images_RGB"};
  f.depth_dir = "Images_Depth";
  f.jet_dir_for_rgb = {{"Images_RGB", "Images_DepthJet"}};
  // TestSet2 frames may ship their annotations in a folder of their own.
  f.annotation_dirs = {"Annotations_RGB", "Annotations_RGB_TestSet2"};
  f.classes = {"person", "crutches", "walking_frame", "wheelchair", "push_wheelchair"};
  f.aliases = {{"pedestrian", "person"}};
  f.list_tag = import_detail::testset_tag;  // TestSet1 → TS1, TestSet2_seqN → TS2
  return import_detail::import_frames(options, f);
}

}  // namespace timclr::annotations
