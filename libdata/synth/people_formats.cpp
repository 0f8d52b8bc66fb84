#include "libdata/synth/people_formats.hpp"

#include <map>
#include <nlohmann/json.hpp>

#include "libdata/annotations/formats/factor_sidecar.hpp"
#include "libdata/annotations/formats/opencv_yaml.hpp"
#include "libdata/annotations/formats/voc_xml.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/synth/detection_common.hpp"

namespace timclr::synth::people_detail {

namespace an = annotations;

const PeopleLayout& people_layout(const std::string& format) {
  static const std::vector<PeopleLayout> layouts = {
      {"ma", "Images_RGB/", "Images_Depth/", "Images_DepthJet/"},
      {"iod", "ImagesQhd/", "Depth/", "DepthJetQhd/"},
      {"voc", "JPEGImages/", "Depth/", ""},
      {"yolo", "images/", "depth/", ""},
      {"coco", "images/", "depth/", ""},
  };
  std::string known;
  for (const auto& l : layouts) {
    if (l.format == format) return l;
    known += (known.empty() ? "" : ", ") + l.format;
  }
  fail("synth people: unknown --format '" + format + "' (known: " + known + ")");
}

namespace {

std::string stem_of(const an::Image& im) { return fs::path(im.rgb).stem().string(); }

std::map<int, std::vector<const an::Annotation*>> boxes_by_image(const an::Dataset& d) {
  std::map<int, std::vector<const an::Annotation*>> out;
  for (const auto& a : d.annotations) out[a.image_id].push_back(&a);
  return out;
}

// MA and IOD: one OpenCV YAML per frame; IOD's coordinates are full-HD pixels.
void write_frames(const an::Dataset& d, const std::string& dir, bool full_hd) {
  auto boxes = boxes_by_image(d);
  for (const auto& im : d.images) {
    const double sx = full_hd ? 1920.0 / im.width : 1, sy = full_hd ? 1080.0 / im.height : 1;
    an::FrameAnnotation file{stem_of(im) + ".png", full_hd ? 1920 : im.width, full_hd ? 1080 : im.height, {}};
    for (const auto* a : boxes[im.id])
      file.objects.push_back({full_hd ? "person" : d.category(a->category_id)->name, a->x * sx, a->y * sy,
                              (a->x + a->w) * sx, (a->y + a->h) * sy, a->depth_m, -1});
    detection_detail::write_text(d.root / dir / (stem_of(im) + ".yml"), an::write_opencv_annotation(file));
  }
}

void write_voc_files(const an::Dataset& d) {
  auto boxes = boxes_by_image(d);
  for (const auto& im : d.images) {
    an::VocAnnotation file;
    file.folder = "people";
    file.filename = stem_of(im) + ".png";
    file.width = im.width;
    file.height = im.height;
    for (const auto* a : boxes[im.id])
      file.objects.push_back({d.category(a->category_id)->name, a->x + 1, a->y + 1, a->x + a->w, a->y + a->h, 0, -1});
    detection_detail::write_text(d.root / "Annotations" / (stem_of(im) + ".xml"), an::write_voc(file));
  }
}

void write_yolo_files(const an::Dataset& d) {
  std::string classes;
  for (const auto& c : d.categories) classes += c.name + "\n";
  detection_detail::write_text(d.root / "classes.txt", classes);
  auto boxes = boxes_by_image(d);
  for (const auto& im : d.images) {
    std::string text;
    for (const auto* a : boxes[im.id]) {
      char line[160];
      std::snprintf(line, sizeof line, "%d %.6f %.6f %.6f %.6f\n", a->category_id - 1, (a->x + a->w / 2) / im.width,
                    (a->y + a->h / 2) / im.height, a->w / im.width, a->h / im.height);
      text += line;
    }
    detection_detail::write_text(d.root / "labels" / (stem_of(im) + ".txt"), text);
  }
}

void write_coco_file(const an::Dataset& d) {
  using nlohmann::json;
  json images = json::array(), annotations = json::array(), categories = json::array();
  for (const auto& c : d.categories)
    categories.push_back({{"id", c.id}, {"name", c.name}, {"supercategory", c.supercategory}});
  for (const auto& im : d.images)
    images.push_back(detection_detail::coco_image(im.id, stem_of(im) + ".png", im.width, im.height));
  for (const auto& a : d.annotations) annotations.push_back(detection_detail::coco_annotation(a));
  detection_detail::write_coco(d.root / "annotations.json", "timclr synthetic people", images, annotations, categories);
}

}  // namespace

void write_people_annotations(const PeopleLayout& layout, const an::Dataset& truth) {
  if (layout.format == "ma") write_frames(truth, "Annotations_RGB", false);
  if (layout.format == "iod") write_frames(truth, "Annotations", true);
  if (layout.format == "voc") write_voc_files(truth);
  if (layout.format == "yolo") write_yolo_files(truth);
  if (layout.format == "coco") write_coco_file(truth);
  an::write_factor_sidecar(truth.root / an::kFactorSidecar, truth);
}

}  // namespace timclr::synth::people_detail
