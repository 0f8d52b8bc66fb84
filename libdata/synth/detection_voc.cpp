// Fixture: USAR-like body-part boxes in Pascal VOC XML (1-based inclusive corners).
#include "libdata/annotations/formats/voc_xml.hpp"
#include "libdata/core/files.hpp"
#include "libdata/synth/detection_common.hpp"
#include "libdata/synth/detection_synth.hpp"

namespace timclr::synth {

using namespace annotations;  // NOLINT: the generators write and return annotations' records

Dataset synth_voc(const DetectionSynthOptions& o) {
  using namespace detection_detail;
  Dataset truth = usar_truth("voc", o.out);
  SplitMix64 rng(o.seed);
  const auto plan = plan_usar(o.images);
  for (const auto& frame : plan) {
    const std::string xml = "Annotations/" + frame.stem + ".xml";
    const std::size_t first = truth.annotations.size();
    const int id = add_usar_frame(truth, frame, "JPEGImages/" + frame.stem + ".png", "Depth/" + frame.stem + ".png",
                                  rng, o.write_images, xml);
    VocAnnotation file;
    file.folder = "USAR";
    file.filename = frame.stem + ".png";
    file.width = kUsarWidth;
    file.height = kUsarHeight;
    for (std::size_t k = first; k < truth.annotations.size(); ++k) {
      const auto& a = truth.annotations[k];
      if (a.image_id != id) continue;
      file.objects.push_back({truth.category(a.category_id)->name, a.x + 1, a.y + 1, a.x + a.w, a.y + a.h, 0, -1});
    }
    write_text(o.out / xml, write_voc(file));
  }
  write_image_sets(o.out / "ImageSets", usar_lists(plan));
  return truth;
}

}  // namespace timclr::synth
