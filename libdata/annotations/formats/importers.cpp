// The one table of importers, and the import summary.
#include <map>
#include <set>

#include "libdata/annotations/formats/importer.hpp"
#include "libdata/core/error.hpp"

namespace timclr::annotations {

const std::vector<Importer>& importers() {
  static const std::vector<Importer> table = {
      {"ma", "Mobility Aids: OpenCV YAML per frame, ImageSets test sets", import_ma,
       "Images_RGB/, Images_Depth/, Images_DepthJet/, Annotations_RGB/ (+ Annotations_RGB_TestSet2/), ImageSets/"},
      {"iod", "InOutDoor People: OpenCV YAML in full-HD pixels, seq0..3 lists", import_iod,
       "Images/ or ImagesQhd/, Depth/, DepthJet/ (DepthJetQhd/), Annotations/, ImageSets/"},
      {"voc", "Pascal VOC XML per image (USAR or any other source)", import_voc,
       "JPEGImages/, Depth/, Annotations/*.xml, ImageSets/"},
      {"yolo", "YOLO txt per image + classes.txt", import_yolo,
       "images/, depth/, labels/*.txt, classes.txt (in the root or beside labels/), ImageSets/"},
      {"coco", "COCO JSON", import_coco,
       "annotations.json (--annotations names another), images/ (file_name is relative to it), depth/ (the "
       "image's depth_file, else its file name with .png), ImageSets/"},
  };
  return table;
}

const Importer& find_importer(const std::string& name) {
  std::string known;
  for (const auto& i : importers()) {
    if (name == i.name) return i;
    known += (known.empty() ? "" : ", ") + std::string(i.name);
  }
  fail("unknown dataset format '" + name + "' (known: " + known + ")");
}

std::string ImportReport::summary() const {
  std::string out = "imported " + std::to_string(images) + " images, " + std::to_string(boxes) + " boxes from " +
                    std::to_string(files) + (files == 1 ? " file" : " files");
  if (clipped) out += "; " + std::to_string(clipped) + " boxes clipped to their image";
  // A COCO file holds many records: say "records" when several skips share one file.
  std::set<std::string> skipped_files;
  for (const auto& s : skipped) skipped_files.insert(s.file);
  if (skipped_files.size() == skipped.size())
    out += "; skipped " + std::to_string(skipped.size()) + (skipped.size() == 1 ? " file\n" : " files\n");
  else
    out += "; skipped " + std::to_string(skipped.size()) + " records in " + std::to_string(skipped_files.size()) +
           (skipped_files.size() == 1 ? " file\n" : " files\n");
  for (const auto& n : notes) out += "note: " + n + "\n";
  constexpr std::size_t kShown = 20;  // a broken tree would otherwise flood the terminal
  for (std::size_t k = 0; k < skipped.size() && k < kShown; ++k) out += "skipped: " + skipped[k].reason + "\n";
  if (skipped.size() > kShown) out += "skipped: ... and " + std::to_string(skipped.size() - kShown) + " more\n";
  for (std::size_t k = 0; k < warnings.size() && k < kShown; ++k) out += "warning: " + warnings[k] + "\n";
  if (warnings.size() > kShown) out += "warning: ... and " + std::to_string(warnings.size() - kShown) + " more\n";
  return out;
}

}  // namespace timclr::annotations
