#include "libdata/annotations/formats/import_common.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>

#include "libdata/annotations/formats/factor_sidecar.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/image_header.hpp"
#include "libdata/core/untrusted_input.hpp"

namespace timclr::annotations::import_detail {

ImportResult empty_result(const std::string& format, const ImportOptions& o) {
  ImportResult r;
  r.dataset.name = format;
  r.dataset.root = o.root;
  return r;
}

fs::path folder(const ImportOptions& o, const std::string& override_dir, const std::string& fallback) {
  if (override_dir.empty()) return o.root / fallback;
  const fs::path p(override_dir);
  return (p.is_absolute() ? p : o.root / p).lexically_normal();
}

std::string relative_to_root(const ImportOptions& o, const fs::path& path) {
  const fs::path rel = path.lexically_normal().lexically_relative(o.root.lexically_normal());
  return rel.empty() ? path.generic_string() : rel.generic_string();
}

std::vector<fs::path> files_in(const fs::path& dir, const std::string& extension) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) fail({dir.string()}, "folder not found (see --root and the --*-dir options)");
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == extension) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

std::string group_of_stem(const std::string& stem) {
  const auto cut = stem.find_last_of('_');
  if (cut == std::string::npos || cut == 0 || cut + 1 == stem.size()) return stem;
  const bool digits = std::all_of(stem.begin() + static_cast<long>(cut) + 1, stem.end(),
                                  [](unsigned char c) { return std::isdigit(c) != 0; });
  return digits ? stem.substr(0, cut) : stem;
}

std::string testset_tag(const std::string& list) {
  if (list.size() >= 3 && list.compare(0, 2, "TS") == 0 && std::isdigit(static_cast<unsigned char>(list[2])))
    return "testset:" + list;
  if (list.compare(0, 7, "TestSet") == 0 && list.size() > 7 && std::isdigit(static_cast<unsigned char>(list[7])))
    return "testset:TS" + std::string(1, list[7]);
  return "imageset:" + list;
}

std::map<std::string, std::vector<std::string>> read_lists(
    const fs::path& dir, const std::function<std::string(const std::string&)>& tag_for) {
  std::map<std::string, std::vector<std::string>> tags;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return tags;
  std::vector<fs::path> lists;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".txt") lists.push_back(e.path());
  std::sort(lists.begin(), lists.end());
  for (const auto& list : lists) {
    const std::string tag = tag_for(list.stem().string());
    if (tag.empty()) continue;
    std::istringstream in(read_file(list, std::uint64_t{64} << 20, "an image list"));
    std::string line;
    while (std::getline(in, line)) {
      line.erase(line.find_last_not_of(" \t\r") + 1);
      line.erase(0, line.find_first_not_of(" \t"));
      if (line.empty() || line[0] == '#') continue;
      // Some copies list "name.png" or "Images/name.png", others the bare stem; VOC's Main lists
      // may add a " 1" flag column.
      const std::string stem = fs::path(line.substr(0, line.find_first_of(" \t"))).stem().string();
      auto& t = tags[stem];
      if (std::find(t.begin(), t.end(), tag) == t.end()) t.push_back(tag);
    }
  }
  return tags;
}

std::string image_path(const ImportOptions& o, const fs::path& dir, const std::string& name, const Where& where) {
  if (!stays_inside_root(name)) fail(where, "image path '" + name + "' is absolute or leaves the dataset root");
  std::string rel = relative_to_root(o, dir / name);  // not const: returned by move
  if (!stays_inside_root(rel)) fail(where, "image path '" + rel + "' leaves the dataset root " + o.root.string());
  if (!resolves_inside(o.root, o.root / rel))
    fail(where, "image path '" + rel + "' is a symbolic link that leads out of the dataset root " + o.root.string());
  return rel;
}

namespace {

struct PixelFormat {
  int width = 0, height = 0, bit_depth = 0, channels = 0;
};

// The header gives size and format without decoding (and is checked against timclr's limits
// before anything allocates by it). Other formats are decoded, within that size, to learn their
// pixel format and that they are readable.
PixelFormat pixel_format(const fs::path& path, const Where& where) {
  const ImageHeader h = check_image_header(path, where);
  if (std::string(h.format) == "png" && h.channels > 0)
    return {static_cast<int>(h.width), static_cast<int>(h.height), h.bit_depth, h.channels};
  const cv::Mat m = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (m.empty()) fail(where, "unreadable image " + path.string());
  return {m.cols, m.rows, m.depth() == CV_16U ? 16 : 8, m.channels()};
}

}  // namespace

namespace {

// For an image that is not there: a hint when the path without its first folders is (a COCO
// file_name "images/x.png" under the default images/ folder looks for images/images/x.png).
void fail_missing(const ImportOptions& o, const std::string& rel, const Where& where, const char* what) {
  std::error_code ec;
  if (fs::exists(o.root / rel, ec)) return;
  std::string hint;
  const fs::path path(rel);
  std::vector<fs::path> parts(path.begin(), path.end());
  for (std::size_t k = 1; k + 1 < parts.size() && hint.empty(); ++k) {
    fs::path tail;
    for (std::size_t i = k; i < parts.size(); ++i) tail /= parts[i];
    if (fs::exists(o.root / tail, ec)) {
      fs::path folder;
      for (std::size_t i = 0; i < k; ++i) folder /= parts[i];
      hint = "; " + tail.generic_string() + " is there: the file name carries its folder already, so give --" + what +
             "-dir . (or the folder it is relative to; the --*-dir folders are relative to --root), not the default " +
             folder.generic_string() + "/";
    }
  }
  fail(where, std::string(what == std::string("rgb") ? "missing image " : "missing depth image ") +
                  (o.root / rel).string() + hint);
}

}  // namespace

Size check_rgb(const ImportOptions& o, const std::string& rgb, const Where& where) {
  if (!o.check_images) return {};
  fail_missing(o, rgb, where, "rgb");
  const PixelFormat f = pixel_format(o.root / rgb, where);
  if (f.width <= 0 || f.height <= 0) fail(where, "image " + rgb + " has no size");
  return {f.width, f.height};
}

void check_stated_size(int width, int height, const Where& where) {
  if (width > 0 && height > 0 && !plausible_image_size(width, height))
    fail(where, std::to_string(width) + "x" + std::to_string(height) + " is more than timclr reads (" +
                    std::to_string(kMaxImageSide) + " per side, " + std::to_string(kMaxImagePixels) + " pixels)");
}

void check_depth(const ImportOptions& o, const std::string& depth, const Where& where) {
  if (!o.check_images || depth.empty()) return;
  fail_missing(o, depth, where, "depth");
  const PixelFormat f = pixel_format(o.root / depth, where);
  if (f.bit_depth != 16 || f.channels != 1)
    fail(where, "depth image " + depth + " is " + std::to_string(f.bit_depth) + "-bit with " +
                    std::to_string(f.channels) + " channel(s); expected 16-bit single-channel millimetres");
}

void place_box(Annotation& a, const Image& im, const ImportOptions& o, const Where& where, ImportReport& report) {
  if (!std::isfinite(a.x) || !std::isfinite(a.y) || !std::isfinite(a.w) || !std::isfinite(a.h))
    fail(where, "box coordinates are not finite");
  if (!(a.w > 0) || !(a.h > 0))
    fail(where, "box has zero or negative size (" + std::to_string(a.w) + " x " + std::to_string(a.h) + ")");
  const double x0 = std::max(0.0, a.x), y0 = std::max(0.0, a.y);
  const double x1 = std::min<double>(im.width, a.x + a.w), y1 = std::min<double>(im.height, a.y + a.h);
  // Rounding in normalised formats (YOLO's 6 decimals) can overshoot by a hair: clamp quietly.
  constexpr double kHair = 0.01;
  if (a.x - x0 > -kHair && a.y - y0 > -kHair && x1 - (a.x + a.w) > -kHair && y1 - (a.y + a.h) > -kHair) {
    a.x = x0, a.y = y0, a.w = std::min(a.w, x1 - x0), a.h = std::min(a.h, y1 - y0);
    return;
  }
  const std::string what = "box [" + std::to_string(a.x) + ", " + std::to_string(a.y) + ", " + std::to_string(a.w) +
                           ", " + std::to_string(a.h) + "] lies outside the " + std::to_string(im.width) + "x" +
                           std::to_string(im.height) + " image";
  if (o.strict) fail(where, what + " (--strict)");
  if (x1 <= x0 || y1 <= y0) fail(where, what + " entirely");
  a.x = x0, a.y = y0, a.w = x1 - x0, a.h = y1 - y0;
  ++report.clipped;
  report.warnings.push_back(located(where, what + "; clipped"));
}

void for_each_file(const std::vector<fs::path>& files, const ImportOptions& o, ImportReport& report,
                   const std::function<void(const fs::path&, const std::string&)>& body) {
  for (const auto& f : files) {
    ++report.files;
    const std::string shown = relative_to_root(o, f);
    try {
      // The annotation folders are the user's choice (they may lie outside the root), but a link
      // inside one must not lead elsewhere: it resolves into the root or into its own folder.
      std::error_code ec;
      if (fs::is_symlink(f, ec) && !resolves_inside(o.root, f) && !resolves_inside(f.parent_path(), f))
        fail({shown}, "is a symbolic link that leads out of the dataset root and its folder");
      body(f, shown);
    } catch (const DataError& e) {
      report.skipped.push_back({shown, e.what()});
    } catch (const nlohmann::json::exception& e) {
      // The JSON and OpenCV parsers' errors are about the file's content, so they count as
      // DataErrors here and still name the file; any other exception is a bug and stops the import.
      report.skipped.push_back({shown, shown + ": " + e.what()});
    } catch (const cv::Exception& e) {
      report.skipped.push_back({shown, shown + ": " + e.msg});
    }
  }
}

void finish(ImportResult& r) {
  attach_factor_sidecar(r);
  r.report.images = r.dataset.images.size();
  r.report.boxes = r.dataset.annotations.size();
  validate(r.dataset, r.dataset.name + " import");
}

}  // namespace timclr::annotations::import_detail
