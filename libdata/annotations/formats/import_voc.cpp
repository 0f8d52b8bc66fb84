// Importer: Pascal VOC XML, one file per image (USAR's body parts or any other source). VOC
// corners are 1-based and inclusive: x = xmin - 1, w = xmax - xmin + 1.
#include <map>
#include <set>

#include "libdata/annotations/formats/import_common.hpp"
#include "libdata/annotations/formats/voc_xml.hpp"

namespace timclr::annotations {

namespace {

struct ParsedFile {
  std::string shown, stem;
  VocAnnotation voc;
};

}  // namespace

ImportResult import_voc(const ImportOptions& o) {
  using namespace import_detail;
  ImportResult r = empty_result("voc", o);
  const fs::path rgb_dir = folder(o, o.rgb_dir, "JPEGImages");
  const fs::path depth_dir = folder(o, o.depth_dir, "Depth");
  const auto lists = read_lists(o.root / "ImageSets", testset_tag);
  // Pass 1 parses every file, so that category ids can follow the sorted class names.
  std::vector<ParsedFile> parsed;
  std::set<std::string> classes;
  for_each_file(files_in(folder(o, o.annotations_dir, "Annotations"), ".xml"), o, r.report,
                [&](const fs::path& file, const std::string& shown) {
                  ParsedFile p{shown, file.stem().string(), read_voc(file, shown)};
                  for (const auto& obj : p.voc.objects) classes.insert(obj.name);
                  parsed.push_back(std::move(p));
                });
  for (const auto& c : classes) r.dataset.ensure_category(c);
  std::set<std::string> seen;
  for (const auto& p : parsed) {
    try {
      Image im;
      const std::string name = p.voc.filename.empty() ? p.stem + ".png" : p.voc.filename;
      im.rgb = image_path(o, rgb_dir, name, {p.shown});
      if (!seen.insert(im.rgb).second) fail({p.shown}, "a second annotation file for image " + im.rgb);
      im.depth = image_path(o, depth_dir, fs::path(name).replace_extension(".png").string(), {p.shown});
      const Size size = check_rgb(o, im.rgb, {p.shown});
      check_depth(o, im.depth, {p.shown});
      im.width = size.width ? size.width : p.voc.width;
      im.height = size.height ? size.height : p.voc.height;
      check_stated_size(im.width, im.height, {p.shown});
      im.group = group_of_stem(p.stem);
      if (auto l = lists.find(p.stem); l != lists.end()) im.tags = l->second;
      std::vector<Annotation> boxes;
      for (const auto& obj : p.voc.objects) {
        Annotation b;
        b.category_id = r.dataset.category_named(obj.name)->id;
        b.x = obj.xmin - 1, b.y = obj.ymin - 1, b.w = obj.xmax - obj.xmin + 1, b.h = obj.ymax - obj.ymin + 1;
        b.source_file = p.shown;
        b.source_line = obj.line;
        place_box(b, im, o, {p.shown, obj.line}, r.report);
        boxes.push_back(b);
      }
      r.dataset.add_image(std::move(im), std::move(boxes));
    } catch (const DataError& e) {
      r.report.skipped.push_back({p.shown, e.what()});
    }
  }
  finish(r);
  return r;
}

}  // namespace timclr::annotations
