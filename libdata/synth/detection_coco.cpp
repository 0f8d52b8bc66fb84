// Fixture: USAR-like body-part boxes as one COCO JSON file; `depth_file` is timclr's extension
// pairing each image with its 16-bit depth PNG.
#include <nlohmann/json.hpp>

#include "libdata/core/files.hpp"
#include "libdata/synth/detection_common.hpp"
#include "libdata/synth/detection_synth.hpp"

namespace timclr::synth {

using namespace annotations;  // NOLINT: the generators write and return annotations' records

Dataset synth_coco(const DetectionSynthOptions& o) {
  using namespace detection_detail;
  using nlohmann::json;
  Dataset truth = usar_truth("coco", o.out);
  json images = json::array(), annotations = json::array(), categories = json::array();
  for (const auto& c : truth.categories)
    categories.push_back({{"id", c.id}, {"name", c.name}, {"supercategory", "body-part"}});
  SplitMix64 rng(o.seed);
  const auto plan = plan_usar(o.images);
  for (const auto& frame : plan) {
    const std::size_t first = truth.annotations.size();
    const int id = add_usar_frame(truth, frame, "images/" + frame.stem + ".png", "depth/" + frame.stem + ".png", rng,
                                  o.write_images, "annotations.json");
    images.push_back(coco_image(id, frame.stem + ".png", kUsarWidth, kUsarHeight));
    for (std::size_t k = first; k < truth.annotations.size(); ++k)
      annotations.push_back(coco_annotation(truth.annotations[k]));
  }
  write_coco(o.out / "annotations.json", "timclr synthetic USAR-like body parts", images, annotations, categories);
  write_image_sets(o.out / "ImageSets", usar_lists(plan));
  return truth;
}

}  // namespace timclr::synth
