// Exporter: the Ultralytics / darknet layout (images/ and labels/ per split, data.yaml).
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <unordered_map>

#include "libdata/annotations/formats/export_images.hpp"
#include "libdata/annotations/formats/exporter.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"

namespace timclr::annotations {

namespace {

// A YAML double-quoted scalar.
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

// data.yaml as Ultralytics reads it: `path` + one folder per split (relative to `path`), names.
std::string data_yaml(const fs::path& dir, const std::set<std::string>& splits, const Dataset& d) {
  std::string out = "# written by timclr labels export --format yolo; labels/ mirrors images/\n";
  out += "path: " + quoted(fs::absolute(dir).lexically_normal().string()) + "\n";
  const auto folder = [](const std::string& split) {
    return split.empty() ? std::string("images") : "images/" + split;
  };
  if (splits.count("")) {
    out += "train: images\nval: images  # the dataset has no split tags: every image in both\n";
  } else {
    for (const auto& s : splits) out += s + ": " + folder(s) + "\n";
    if (!splits.count("val") && splits.count("test"))
      out += "val: images/test  # no 'val' split: the test split validates\n";
  }
  out += "nc: " + std::to_string(d.categories.size()) + "\nnames:\n";
  for (std::size_t k = 0; k < d.categories.size(); ++k)
    out += "  " + std::to_string(k) + ": " + quoted(d.categories[k].name) + "\n";
  return out;
}

}  // namespace

void export_yolo(const Dataset& d, const fs::path& dir, const ExportOptions& options) {
  using export_detail::place_image;
  if (options.images == ExportOptions::Images::kNone)
    fail("export yolo: the layout needs images/ beside labels/ (link or copy the images)");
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
  bool any_split = false;
  for (const auto& im : d.images) any_split = any_split || !im.tag_value("split").empty();
  const auto split_of = [&](const Image& im) {
    const std::string s = im.tag_value("split");
    return !any_split ? std::string() : s.empty() ? std::string("unsplit") : s;
  };
  std::set<std::string> splits, stems;
  for (const auto& im : d.images) {
    const std::string split = split_of(im), stem = fs::path(im.rgb).stem().string();
    splits.insert(split);
    if (!stems.insert(split + "/" + stem).second)
      fail("export yolo: two images" + (split.empty() ? std::string() : " of split '" + split + "'") +
           " share the file stem '" + stem + "' (" + im.rgb + "); YOLO pairs labels with images by stem");
  }
  // Each folder is built under a temporary name and renamed whole: one rename instead of an
  // fsync per file (100,000-box exports), and no half-written folder if interrupted.
  const fs::path labels_dir = dir / "labels", images_dir = dir / "images", depth_dir = dir / "depth";
  const fs::path labels_temp = partial_path(labels_dir), images_temp = partial_path(images_dir),
                 depth_temp = partial_path(depth_dir);
  for (const auto& p : {labels_temp, images_temp, depth_temp}) fs::remove_all(p);
  fs::create_directories(labels_temp);
  fs::create_directories(images_temp);
  bool any_depth = false;
  for (const auto& im : d.images) {
    const fs::path rgb(im.rgb);
    const fs::path sub = split_of(im), stem = rgb.stem();
    fs::create_directories(labels_temp / sub);
    const fs::path label = labels_temp / sub / (stem.string() + ".txt");
    std::ofstream out(label, std::ios::binary);
    out << labels[im.id];
    if (!out.flush()) fail({label.string()}, "write failed (disk full?)");
    place_image(d.root / rgb, images_temp / sub / (stem.string() + rgb.extension().string()), options.images);
    if (!im.depth.empty()) {
      any_depth = true;
      place_image(d.root / im.depth, depth_temp / sub / (stem.string() + fs::path(im.depth).extension().string()),
                  options.images);
    }
  }
  export_detail::publish_folder(labels_temp, labels_dir);
  export_detail::publish_folder(images_temp, images_dir);
  if (any_depth)
    export_detail::publish_folder(depth_temp, depth_dir);
  else
    fs::remove_all(depth_dir);
  write_file_atomic(dir / "classes.txt", classes);
  write_file_atomic(dir / "data.yaml", data_yaml(dir, splits, d));
}

}  // namespace timclr::annotations
