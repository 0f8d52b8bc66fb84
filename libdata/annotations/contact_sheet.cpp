#include "libdata/annotations/contact_sheet.hpp"

#include <algorithm>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <unordered_map>

#include "libdata/annotations/figure.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/image_header.hpp"
#include "libdata/depth/depth_colour.hpp"

namespace timclr::annotations {

namespace {

cv::Scalar colour_of(int index) {
  static const cv::Scalar palette[] = {{0, 255, 0},   {0, 0, 255},   {255, 0, 0},   {0, 255, 255},
                                       {255, 0, 255}, {255, 255, 0}, {0, 128, 255}, {255, 128, 0}};
  return palette[static_cast<std::size_t>(index) % std::size(palette)];
}

// The value a box is coloured by: the factor's text, fractions binned in fifths; "-" when absent.
std::string colour_key(const Annotation& a, const Image& im, const std::string& factor) {
  const FactorValue* v = find_factor(a.factors, im.factors, factor);
  if (!v) return "-";
  if (const double* x = std::get_if<double>(v); x && *x >= 0 && *x <= 1) {
    const int bin = std::min(4, static_cast<int>(*x * 5));
    return factor_text(bin / 5.0) + "-" + factor_text((bin + 1) / 5.0);
  }
  return factor_text(*v);
}

std::string caption(const Image& im) {
  std::string out;
  for (const auto& [k, v] : im.factors) {
    const auto* text = std::get_if<std::string>(&v);
    if (text && *text != "none" && *text != "normal") out += (out.empty() ? "" : " ") + k + ":" + *text;
  }
  return out.empty() ? "(no image factor)" : out;
}

// Black on the bright palette colours, white on the dark ones.
cv::Scalar text_colour_on(const cv::Scalar& c) {
  return 0.114 * c[0] + 0.587 * c[1] + 0.299 * c[2] > 140 ? cv::Scalar::all(0) : cv::Scalar::all(255);
}

// An image that is missing, unreadable, or whose header claims more than timclr reads (checked
// before OpenCV allocates by it) reads as empty.
cv::Mat read_if_sane(const fs::path& path, int flags) {
  if (path.empty()) return {};
  try {
    check_image_header(path, {path.string()});
  } catch (const DataError&) {
    return {};
  }
  return cv::imread(path.string(), flags);
}

cv::Mat load_or_placeholder(const fs::path& path, int flags, cv::Size size, const std::string& what) {
  cv::Mat m = read_if_sane(path, flags);
  if (!m.empty()) return m;
  cv::Mat grey(size, CV_8UC3, cv::Scalar::all(90));
  cv::putText(grey, what + " missing", {10, 30}, cv::FONT_HERSHEY_SIMPLEX, 1.0, {255, 255, 255}, 2);
  return grey;
}

}  // namespace

cv::Mat contact_sheet(const Dataset& d, int count, int tile_width, const std::string& color_by) {
  if (d.images.empty()) fail("draw: the dataset has no images");
  std::map<std::string, int> colour_index;  // factor value -> palette index, in sorted order
  std::unordered_map<int, const Image*> image_of;
  for (const auto& im : d.images) image_of[im.id] = &im;
  if (!color_by.empty()) {
    for (const auto& a : d.annotations) colour_index[colour_key(a, *image_of.at(a.image_id), color_by)] = 0;
    int next = 0;
    for (auto& [value, index] : colour_index) index = next++;
  }
  const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(std::max(1, count)), d.images.size());
  std::unordered_map<int, std::vector<const Annotation*>> boxes;
  for (const auto& a : d.annotations) boxes[a.image_id].push_back(&a);
  std::vector<cv::Mat> tiles;
  int tile_height = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const Image& im = d.images[k * d.images.size() / n];
    const cv::Size size(im.width, im.height);
    cv::Mat rgb = load_or_placeholder(d.root / im.rgb, cv::IMREAD_COLOR, size, "RGB");
    cv::Mat depth = im.depth.empty() ? cv::Mat() : read_if_sane(d.root / im.depth, cv::IMREAD_UNCHANGED);
    depth = depth.type() == CV_16UC1 ? depth::colorize_depth(depth) : load_or_placeholder({}, 0, size, "16-bit depth");
    // Boxes and names are drawn at the tile's scale, so a label stays readable whatever the
    // image size: the name (and the factor value with --color-by) on a box of its colour.
    const double scale = static_cast<double>(tile_width) / size.width;
    const cv::Size tile(tile_width, std::max(1, cvRound(size.height * scale)));
    cv::resize(rgb, rgb, tile, 0, 0, cv::INTER_AREA);
    cv::resize(depth, depth, tile, 0, 0, cv::INTER_NEAREST);
    for (const Annotation* a : boxes[im.id]) {
      const cv::Rect r(cvRound(a->x * scale), cvRound(a->y * scale), cvRound(a->w * scale), cvRound(a->h * scale));
      std::string name = d.category(a->category_id)->name;
      int colour = a->category_id;
      if (!color_by.empty()) {
        const std::string value = colour_key(*a, im, color_by);
        name += " " + value;
        colour = colour_index.at(value);
      }
      int baseline = 0;
      const cv::Size text = cv::getTextSize(name, cv::FONT_HERSHEY_SIMPLEX, 0.45, 1, &baseline);
      const cv::Point corner(r.x, std::max(text.height + 4, r.y));
      for (cv::Mat* m : {&rgb, &depth}) {
        cv::rectangle(*m, r, colour_of(colour), 2);
        cv::rectangle(*m, {corner.x, corner.y - text.height - 4}, {corner.x + text.width + 4, corner.y},
                      colour_of(colour), cv::FILLED);
        cv::putText(*m, name, {corner.x + 2, corner.y - 3}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
                    text_colour_on(colour_of(colour)), 1, cv::LINE_AA);
      }
    }
    if (!color_by.empty()) {
      const std::string text = caption(im);
      cv::rectangle(rgb, cv::Rect(0, 0, rgb.cols, 18), cv::Scalar::all(0), cv::FILLED);
      cv::putText(rgb, text, {4, 13}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar::all(255), 1, cv::LINE_AA);
    }
    cv::Mat pair;
    cv::hconcat(rgb, depth, pair);
    tile_height = std::max(tile_height, pair.rows);
    tiles.push_back(pair);
  }
  const int columns = n >= 4 ? 2 : 1;
  const int rows = static_cast<int>((n + columns - 1) / columns);
  constexpr int kLegend = 24;  // the depth scale under the tiles (depth/depth_colour.hpp)
  cv::Mat sheet(rows * tile_height + kLegend, columns * 2 * tile_width, CV_8UC3, cv::Scalar::all(30));
  depth::draw_depth_legend(sheet, cv::Point(6, rows * tile_height + 1), depth::kColourNearMm, depth::kColourFarMm,
                           cv::Scalar::all(230));
  for (std::size_t k = 0; k < tiles.size(); ++k) {
    const int r = static_cast<int>(k) / columns, c = static_cast<int>(k) % columns;
    const cv::Mat& t = tiles[k];
    const int w = std::min(t.cols, 2 * tile_width);  // resizing may round one column over
    cv::Mat target = sheet(cv::Rect(c * 2 * tile_width, r * tile_height, w, t.rows));
    t(cv::Rect(0, 0, w, t.rows)).copyTo(target);
  }
  return sheet;
}

void write_contact_sheet(const fs::path& path, const cv::Mat& sheet) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", sheet, bytes)) fail({path.string()}, "PNG encoding failed");
  write_file_atomic(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace timclr::annotations
