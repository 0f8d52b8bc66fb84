// Fixture: USAR-like body-part boxes as YOLO txt (class cx cy w h, normalised) + classes.txt.
#include <cstdio>

#include "libdata/core/files.hpp"
#include "libdata/synth/detection_common.hpp"
#include "libdata/synth/detection_synth.hpp"

namespace timclr::synth {

using namespace annotations;  // NOLINT: the generators write and return annotations' records

Dataset synth_yolo(const DetectionSynthOptions& o) {
  using namespace detection_detail;
  Dataset truth = usar_truth("yolo", o.out);
  std::string classes;
  for (const auto& c : usar_classes()) classes += c + "\n";
  write_file_atomic(o.out / "classes.txt", classes);
  SplitMix64 rng(o.seed);
  const auto plan = plan_usar(o.images);
  for (const auto& frame : plan) {
    const std::string txt = "labels/" + frame.stem + ".txt";
    const std::size_t first = truth.annotations.size();
    add_usar_frame(truth, frame, "images/" + frame.stem + ".png", "depth/" + frame.stem + ".png", rng, o.write_images,
                   txt);
    std::string text;
    for (std::size_t k = first; k < truth.annotations.size(); ++k) {
      const auto& a = truth.annotations[k];
      char line[160];
      std::snprintf(line, sizeof line, "%d %.6f %.6f %.6f %.6f\n", a.category_id - 1, (a.x + a.w / 2) / kUsarWidth,
                    (a.y + a.h / 2) / kUsarHeight, a.w / kUsarWidth, a.h / kUsarHeight);
      text += line;
    }
    write_text(o.out / txt, text);  // empty file = an image without boxes
  }
  write_image_sets(o.out / "ImageSets", usar_lists(plan));
  return truth;
}

}  // namespace timclr::synth
