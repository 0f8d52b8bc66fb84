// Importer: YOLO txt labels ("class cx cy w h", normalised to the image) + classes.txt. The
// image must be opened for its size, whatever --no-check-images says.
#include <cmath>
#include <cstdlib>
#include <set>
#include <sstream>

#include "libdata/annotations/formats/import_common.hpp"
#include "libdata/annotations/formats/opencv_yaml.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/untrusted_input.hpp"

namespace timclr::annotations {

namespace {

// A label file holds one ~40-byte line per box: 16 MiB is 400,000 boxes on one image.
constexpr std::uint64_t kMaxLabelBytes = std::uint64_t{16} << 20;
constexpr std::uint64_t kMaxClassesBytes = std::uint64_t{1} << 20;

std::vector<std::string> read_classes(const fs::path& labels, const ImportOptions& o) {
  for (const fs::path& p : {o.root / "classes.txt", labels.parent_path() / "classes.txt", labels / "classes.txt"}) {
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) continue;
    // Line k names class k-1: a blank or repeated name would shift or merge the ids of every
    // class after it, so both are errors here (blank lines at the end are harmless).
    const std::string shown = import_detail::relative_to_root(o, p);
    std::vector<std::string> names;
    std::set<std::string> seen;
    std::istringstream in(read_file(p, kMaxClassesBytes, "a classes.txt"));
    std::string line;
    long blank = -1;  // first blank line not yet followed by a name
    for (long n = 1; std::getline(in, line); ++n) {
      line.erase(line.find_last_not_of(" \t\r") + 1);
      if (line.empty()) {
        if (blank < 0) blank = n;
        continue;
      }
      if (blank > 0) fail({shown, blank}, "empty class name (class " + std::to_string(names.size()) + ")");
      if (!seen.insert(line).second) fail({shown, n}, "duplicate class name '" + excerpt(line) + "'");
      names.push_back(line);
    }
    if (names.empty()) fail({shown}, "no class names");
    return names;
  }
  fail({(o.root / "classes.txt").string()}, "classes.txt not found (one class name per line, index 0 first)");
}

double field(std::istringstream& in, const Where& where, const char* what) {
  std::string token;
  if (!(in >> token)) fail(where, std::string("missing ") + what + " (expected: class cx cy w h)");
  char* end = nullptr;
  const double v = std::strtod(token.c_str(), &end);
  if (*end != '\0' || !std::isfinite(v)) fail(where, std::string(what) + " is not a number: '" + excerpt(token) + "'");
  return v;
}

std::string find_image(const fs::path& dir, const std::string& stem, const Where& where) {
  for (const char* ext : {".png", ".jpg", ".jpeg", ".bmp"}) {
    std::error_code ec;
    if (fs::exists(dir / (stem + ext), ec)) return stem + ext;
  }
  fail(where, "no image " + stem + ".png (or .jpg) in " + dir.string());
}

}  // namespace

ImportResult import_yolo(const ImportOptions& o) {
  using namespace import_detail;
  ImportResult r = empty_result("yolo", o);
  const fs::path labels = folder(o, o.annotations_dir, "labels");
  const fs::path rgb_dir = folder(o, o.rgb_dir, "images"), depth_dir = folder(o, o.depth_dir, "depth");
  const auto classes = read_classes(labels, o);
  for (const auto& c : classes) r.dataset.ensure_category(c);
  const auto lists = read_lists(o.root / "ImageSets", testset_tag);
  ImportOptions sized = o;
  sized.check_images = true;
  auto files = files_in(labels, ".txt");
  files.erase(
      std::remove_if(files.begin(), files.end(), [](const fs::path& p) { return p.filename() == "classes.txt"; }),
      files.end());
  for_each_file(files, o, r.report, [&](const fs::path& file, const std::string& shown) {
    const std::string text = read_file(file, kMaxLabelBytes, "a YOLO label file");
    if (const auto bad = first_invalid_utf8(text); bad != std::string::npos)
      fail({shown}, "not UTF-8 (byte " + std::to_string(bad) + ")");
    const std::string stem = file.stem().string();
    Image im;
    im.rgb = image_path(o, rgb_dir, find_image(rgb_dir, stem, {shown}), {shown});
    im.depth = image_path(o, depth_dir, stem + ".png", {shown});
    const Size size = check_rgb(sized, im.rgb, {shown});
    check_depth(o, im.depth, {shown});
    im.width = size.width, im.height = size.height;
    im.group = group_of_stem(stem);
    if (auto l = lists.find(stem); l != lists.end()) im.tags = l->second;
    std::vector<Annotation> boxes;
    std::istringstream lines(text);
    std::string line;
    for (long n = 1; std::getline(lines, line); ++n) {
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      const Where where(shown, n);
      std::istringstream in(line);
      const double cls = field(in, where, "class");
      if (cls != std::floor(cls) || cls < 0 || cls >= static_cast<double>(classes.size()))
        fail(where, "class index " + std::to_string(cls) + " is not in classes.txt (0.." +
                        std::to_string(classes.size() - 1) + ")");
      const double cx = field(in, where, "cx"), cy = field(in, where, "cy");
      const double w = field(in, where, "w"), h = field(in, where, "h");
      Annotation b;
      b.category_id = static_cast<int>(cls) + 1;
      b.x = (cx - w / 2) * im.width, b.y = (cy - h / 2) * im.height, b.w = w * im.width, b.h = h * im.height;
      b.source_file = shown;
      b.source_line = n;
      place_box(b, im, o, where, r.report);
      boxes.push_back(b);
    }
    r.dataset.add_image(std::move(im), std::move(boxes));
  });
  finish(r);
  return r;
}

}  // namespace timclr::annotations
