// Exporter: YOLO txt labels + classes.txt + an image list, as darknet reads them.
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <unordered_map>

#include "libdata/annotations/exporter.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"

namespace timclr::annotations {

void export_yolo(const Dataset& d, const fs::path& dir) {
  std::map<int, int> class_index;  // category id → 0-based line of classes.txt
  std::string classes;
  for (const auto& c : d.categories) {
    class_index[c.id] = static_cast<int>(class_index.size());
    classes += c.name + "\n";
  }
  std::unordered_map<int, std::string> labels;
  std::unordered_map<int, const Image*> image_of;
  for (const auto& im : d.images) {
    labels[im.id];
    image_of[im.id] = &im;
  }
  for (const auto& a : d.annotations) {
    const Image& im = *image_of.at(a.image_id);
    char line[160];
    std::snprintf(line, sizeof line, "%d %.6f %.6f %.6f %.6f\n", class_index.at(a.category_id),
                  (a.x + a.w / 2) / im.width, (a.y + a.h / 2) / im.height, a.w / im.width, a.h / im.height);
    labels[a.image_id] += line;
  }
  std::set<std::string> stems;
  for (const auto& im : d.images)
    if (!stems.insert(fs::path(im.rgb).stem().string()).second)
      fail("export yolo: two images share the file stem '" + fs::path(im.rgb).stem().string() + "' (" + im.rgb +
           "); YOLO pairs labels with images by stem");
  // The label folder is written under a temporary name and renamed whole: one rename instead of
  // an fsync per file (100,000-box exports), and no half-written folder if interrupted.
  const fs::path labels_dir = dir / "labels", temp = partial_path(labels_dir);
  fs::remove_all(temp);
  fs::create_directories(temp);
  std::string list;
  for (const auto& im : d.images) {
    const std::string stem = fs::path(im.rgb).stem().string();
    std::ofstream out(temp / (stem + ".txt"), std::ios::binary);
    out << labels[im.id];
    if (!out.flush()) fail({(temp / (stem + ".txt")).string()}, "write failed (disk full?)");
    list += (fs::absolute(d.root) / im.rgb).lexically_normal().string() + "\n";
  }
  fs::remove_all(labels_dir);
  fs::rename(temp, labels_dir);
  write_file_atomic(dir / "classes.txt", classes);
  write_file_atomic(dir / "images.txt", list);
}

}  // namespace timclr::annotations
