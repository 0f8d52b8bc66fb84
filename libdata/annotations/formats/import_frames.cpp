#include "libdata/annotations/formats/import_frames.hpp"

#include <set>
#include <sstream>

#include "libdata/annotations/formats/import_common.hpp"
#include "libdata/annotations/formats/opencv_yaml.hpp"

namespace timclr::annotations::import_detail {

namespace {

std::string pick_rgb_dir(const ImportOptions& o, const FrameFormat& f) {
  if (!o.rgb_dir.empty()) return o.rgb_dir;
  for (const auto& d : f.rgb_dirs)
    if (fs::is_directory(o.root / d)) return d;
  return f.rgb_dirs.front();
}

std::vector<fs::path> annotation_files(const ImportOptions& o, const FrameFormat& f) {
  if (!o.annotations_dir.empty()) return files_in(folder(o, o.annotations_dir, ""), ".yml");
  std::vector<fs::path> all;
  for (const auto& d : f.annotation_dirs)
    if (fs::is_directory(o.root / d)) {
      auto some = files_in(o.root / d, ".yml");
      all.insert(all.end(), some.begin(), some.end());
    }
  if (all.empty()) files_in(o.root / f.annotation_dirs.front(), ".yml");  // names the missing folder
  return all;
}

struct Context {
  const ImportOptions& o;
  const FrameFormat& f;
  std::string rgb_dir;
  fs::path rgb_folder, depth_folder, jet_folder;
  std::map<std::string, std::vector<std::string>> lists;
  std::set<std::string> seen_images;
  std::map<std::string, std::size_t> rescaled;  // "960x540" → images
  std::map<std::string, std::size_t> aliased;   // "pedestrian -> person" → boxes
};

void import_one(Context& c, ImportResult& r, const fs::path& file, const std::string& shown) {
  const FrameAnnotation a = read_opencv_annotation(file, shown);
  const std::string stem = file.stem().string();
  const std::string name = a.filename.empty() ? stem + ".png" : a.filename;
  Image im;
  im.rgb = image_path(c.o, c.rgb_folder, name, {shown});
  if (!c.seen_images.insert(im.rgb).second) fail({shown}, "a second annotation file for image " + im.rgb);
  im.depth = image_path(c.o, c.depth_folder, name, {shown});
  if (!c.jet_folder.empty()) im.depth_jet = image_path(c.o, c.jet_folder, name, {shown});
  const Size size = check_rgb(c.o, im.rgb, {shown});
  check_depth(c.o, im.depth, {shown});
  const auto known = c.f.size_of_rgb_dir.find(c.rgb_dir);
  im.width = size.width ? size.width : known != c.f.size_of_rgb_dir.end() ? known->second.first : a.width;
  im.height = size.height ? size.height : known != c.f.size_of_rgb_dir.end() ? known->second.second : a.height;
  import_detail::check_stated_size(im.width, im.height, {shown});
  const double from_w = c.f.full_hd_coordinates ? 1920 : a.width, from_h = c.f.full_hd_coordinates ? 1080 : a.height;
  const double sx = im.width / from_w, sy = im.height / from_h;
  if (c.f.full_hd_coordinates && (sx != 1 || sy != 1))
    ++c.rescaled[std::to_string(im.width) + "x" + std::to_string(im.height)];
  const auto listed = c.lists.find(stem);
  im.group = group_of_stem(stem);
  if (listed != c.lists.end())
    for (const auto& tag : listed->second) {
      if (tag.compare(0, 6, "group:") == 0)
        im.group = tag.substr(6);
      else
        im.tags.push_back(tag);
    }
  std::vector<Annotation> boxes;
  for (const auto& obj : a.objects) {
    const Where where(shown, obj.line);
    std::string cls = obj.name;
    if (auto alias = c.f.aliases.find(cls); alias != c.f.aliases.end())
      ++c.aliased[cls + " -> " + alias->second], cls = alias->second;
    const Category* cat = r.dataset.category_named(cls);
    if (!cat) {
      std::string known_names;
      for (const auto& k : c.f.classes) known_names += (known_names.empty() ? "" : " ") + k;
      fail(where, "unknown " + c.f.name + " class '" + obj.name + "' (known: " + known_names + ")");
    }
    Annotation b;
    b.category_id = cat->id;
    b.x = obj.xmin * sx, b.y = obj.ymin * sy, b.w = (obj.xmax - obj.xmin) * sx, b.h = (obj.ymax - obj.ymin) * sy;
    b.depth_m = obj.depth_m;
    b.source_file = shown;
    b.source_line = obj.line;
    place_box(b, im, c.o, where, r.report);
    boxes.push_back(b);
  }
  // Only a fully read file is added: a half-annotated image would teach false negatives.
  r.dataset.add_image(std::move(im), std::move(boxes));
}

}  // namespace

ImportResult import_frames(const ImportOptions& o, const FrameFormat& f) {
  ImportResult r = empty_result(f.name, o);
  for (const auto& cls : f.classes) r.dataset.ensure_category(cls);
  Context c{o, f, pick_rgb_dir(o, f), {}, {}, {}, {}, {}, {}, {}};
  c.rgb_folder = folder(o, c.rgb_dir, "");
  c.depth_folder = folder(o, o.depth_dir.empty() ? f.depth_dir : o.depth_dir, "");
  if (auto jet = f.jet_dir_for_rgb.find(c.rgb_dir); jet != f.jet_dir_for_rgb.end() && o.rgb_dir.empty())
    c.jet_folder = o.root / jet->second;
  c.lists = read_lists(o.root / "ImageSets", f.list_tag);
  for_each_file(annotation_files(o, f), o, r.report,
                [&](const fs::path& file, const std::string& shown) { import_one(c, r, file, shown); });
  for (const auto& [size, n] : c.rescaled)
    r.report.notes.push_back(f.name + ": box coordinates are in full-HD pixels (1920x1080); rescaled to " + size +
                             " (" + c.rgb_dir + ") for " + std::to_string(n) + " images");
  for (const auto& [renamed, n] : c.aliased)
    r.report.notes.push_back(f.name + ": " + std::to_string(n) + " boxes used the old class name " + renamed +
                             " (read as the current one)");
  finish(r);
  return r;
}

}  // namespace timclr::annotations::import_detail
