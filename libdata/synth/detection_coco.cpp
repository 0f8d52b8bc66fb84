// Fixture: USAR-like body-part boxes as one COCO JSON file; `depth_file` is timclr's extension
// pairing each image with its 16-bit depth PNG.
#include <nlohmann/json.hpp>

#include "libdata/core/files.hpp"
#include "libdata/synth/detection_common.hpp"
#include "libdata/synth/detection_synth.hpp"

namespace timclr::annotations {

Dataset synth_coco(const SynthOptions& o) {
  using namespace synth_detail;
  using nlohmann::json;
  Dataset truth;
  truth.name = "coco";
  truth.root = o.out;
  json images = json::array(), annotations = json::array(), categories = json::array();
  for (const auto& c : usar_classes()) {
    const int id = truth.ensure_category(c);
    categories.push_back({{"id", id}, {"name", c}, {"supercategory", "body-part"}});
  }
  SplitMix64 rng(o.seed);
  const auto plan = plan_usar(o.images);
  for (const auto& frame : plan) {
    const std::size_t first = truth.annotations.size();
    const int id = add_usar_frame(truth, frame, "images/" + frame.stem + ".png", "depth/" + frame.stem + ".png", rng,
                                  o.write_images, "annotations.json");
    images.push_back({{"id", id},
                      {"file_name", frame.stem + ".png"},
                      {"depth_file", frame.stem + ".png"},
                      {"width", kUsarWidth},
                      {"height", kUsarHeight}});
    for (std::size_t k = first; k < truth.annotations.size(); ++k) {
      const auto& a = truth.annotations[k];
      annotations.push_back({{"id", a.id},
                             {"image_id", a.image_id},
                             {"category_id", a.category_id},
                             {"bbox", {a.x, a.y, a.w, a.h}},
                             {"area", a.w * a.h},
                             {"iscrowd", 0}});
    }
  }
  write_json_atomic(o.out / "annotations.json", {{"info", {{"description", "timclr synthetic USAR-like body parts"}}},
                                                 {"images", images},
                                                 {"annotations", annotations},
                                                 {"categories", categories}});
  write_image_sets(o.out / "ImageSets", usar_lists(plan));
  return truth;
}

}  // namespace timclr::annotations
