#include "liblearn/deploy/detect_job.hpp"

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iomanip>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/image_header.hpp"
#include "libdata/eval/coco_results.hpp"
#include "liblearn/deploy/detector.hpp"

namespace timclr::deploy {

namespace fs = std::filesystem;

std::string DetectReport::category_name(std::int64_t id) const {
  for (std::size_t k = 0; k < category_ids.size(); ++k)
    if (category_ids[k] == id) return category_names[k];
  return std::to_string(id);
}

namespace {

struct Item {
  fs::path rgb, depth;
};

struct Loaded {
  cv::Mat bgr, depth;  // source size: B, G, R order as read; CV_16UC1 or empty
};

Loaded load(const Item& item) {
  Loaded l;
  // The importers' header checks before any decode: a 12000 x 12000 PNG would take 1 GB.
  check_image_header(item.rgb, Where(item.rgb.string()));
  if (!item.depth.empty()) check_image_header(item.depth, Where(item.depth.string()));
  l.bgr = cv::imread(item.rgb.string(), cv::IMREAD_COLOR);
  if (l.bgr.empty()) fail({item.rgb.string()}, "cannot read the image (missing, or not an image OpenCV decodes)");
  if (!item.depth.empty()) {
    l.depth = cv::imread(item.depth.string(), cv::IMREAD_ANYDEPTH);
    if (l.depth.empty()) fail({item.depth.string()}, "cannot read the depth image");
    if (l.depth.type() != CV_16UC1) fail({item.depth.string()}, "depth must be a 16-bit PNG of millimetres");
    if (l.depth.size() != l.bgr.size())
      fail({item.depth.string()}, "depth is " + std::to_string(l.depth.cols) + "x" + std::to_string(l.depth.rows) +
                                      " but the RGB image is " + std::to_string(l.bgr.cols) + "x" +
                                      std::to_string(l.bgr.rows) + " (register depth to the RGB grid first)");
  }
  return l;
}

std::vector<eval::CocoDetection> run_one(Detector& detector, const Loaded& l, int image_id) {
  std::vector<eval::CocoDetection> out;
  for (const auto& d : detector.detect(l.bgr, l.depth)) {
    eval::CocoDetection c;
    c.image_id = image_id;
    c.category_id = d.category_id;
    c.box = {d.x1, d.y1, static_cast<double>(d.x2) - d.x1, static_cast<double>(d.y2) - d.y1};
    c.score = d.score;
    out.push_back(c);
  }
  return out;
}

void draw(cv::Mat& bgr, const DetectReport& report, const std::vector<eval::CocoDetection>& dets) {
  const int thick = std::max(1, bgr.cols / 400);
  for (const auto& d : dets) {
    const cv::Rect r(cvRound(d.box.x), cvRound(d.box.y), cvRound(d.box.w), cvRound(d.box.h));
    const cv::Scalar colour(40, 220, 40);
    cv::rectangle(bgr, r, colour, thick);
    std::ostringstream label;
    label << report.category_name(d.category_id) << " " << std::fixed << std::setprecision(2) << d.score;
    int base = 0;
    const double scale = 0.4 + bgr.cols / 1600.0;
    const auto ts = cv::getTextSize(label.str(), cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base);
    const cv::Point at(r.x, std::max(ts.height + 2, r.y - 2));
    cv::rectangle(bgr, at + cv::Point(0, base), at + cv::Point(ts.width, -ts.height - 2), colour, cv::FILLED);
    cv::putText(bgr, label.str(), at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
}

// A COCO file's images by file_name, and by the name's last part when that is unique (a folder
// given to --rgb holds the files, their COCO names may carry a subfolder). The match gives the
// image's id and its file_name as the user's file wrote it.
struct CocoImage {
  int id = 0;
  std::string file_name;
};
struct CocoIds {
  std::map<std::string, CocoImage> by_name, by_base;
  std::set<std::string> ambiguous_base;
  std::string file;
  CocoImage find(const fs::path& rgb, const fs::path& rgb_root) const {
    const auto rel =
        rgb_root.empty() ? rgb.filename().generic_string() : rgb.lexically_relative(rgb_root).generic_string();
    if (auto it = by_name.find(rel); it != by_name.end()) return it->second;
    const auto base = rgb.filename().string();
    if (auto it = by_base.find(base); it != by_base.end() && !ambiguous_base.count(base)) return it->second;
    fail({file}, "no image with file_name '" + rel + "' (or '" + base + "'), for " + rgb.string() +
                     ": --coco must be the COCO file that lists these images");
  }
};

CocoIds read_coco_ids(const std::string& file) {
  CocoIds ids;
  ids.file = file;
  const auto doc = read_json(file, std::uint64_t{512} << 20, "a COCO annotation file");
  if (!doc.is_object() || !doc.contains("images") || !doc["images"].is_array())
    fail({file}, "$.images: missing or not an array (not a COCO file?)");
  for (std::size_t k = 0; k < doc["images"].size(); ++k) {
    const auto& im = doc["images"][k];
    if (!im.is_object() || !im.contains("id") || !im["id"].is_number_integer() || !im.contains("file_name") ||
        !im["file_name"].is_string())
      fail({file}, "$.images[" + std::to_string(k) + "]: needs an integer id and a string file_name");
    const auto written = im["file_name"].get<std::string>();
    const auto name = fs::path(written).lexically_normal().generic_string();
    const CocoImage image{im["id"].get<int>(), written};
    ids.by_name[name] = image;
    const auto base = fs::path(name).filename().string();
    if (!ids.by_base.emplace(base, image).second) ids.ambiguous_base.insert(base);
  }
  return ids;
}

bool is_image(const fs::path& p) {
  auto ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp";
}

// The images of a request: a list file's lines, a folder's images (sorted, depth by file name),
// or the one image.
std::vector<Item> inputs(const DetectRequest& r, bool& single) {
  std::vector<Item> items;
  single = false;
  if (!r.list.empty()) {
    std::ifstream in(r.list);
    if (!in) fail({r.list}, "cannot open the list");
    std::string line;
    for (long n = 1; std::getline(in, line); ++n) {
      std::istringstream words(line);
      Item item;
      std::string a, b, extra;
      if (!(words >> a)) continue;
      words >> b;
      if (words >> extra) fail({r.list + ":" + std::to_string(n)}, "expected 'RGB [DEPTH]'");
      const auto base = fs::path(r.list).parent_path();
      item.rgb = fs::path(a).is_absolute() ? fs::path(a) : base / a;
      if (!b.empty()) item.depth = fs::path(b).is_absolute() ? fs::path(b) : base / b;
      items.push_back(item);
    }
  } else if (fs::is_directory(r.rgb)) {
    for (const auto& e : fs::directory_iterator(r.rgb))
      if (e.is_regular_file() && is_image(e.path())) items.push_back({e.path(), {}});
    std::sort(items.begin(), items.end(), [](const Item& a, const Item& b) { return a.rgb < b.rgb; });
    if (!r.depth.empty())
      for (auto& item : items) {
        auto d = fs::path(r.depth) / item.rgb.filename();
        d.replace_extension(".png");
        if (!fs::exists(d)) fail({d.string()}, "no depth image for " + item.rgb.string());
        item.depth = d;
      }
  } else {
    single = true;
    items.push_back({r.rgb, r.depth});
  }
  if (items.empty()) fail({!r.list.empty() ? r.list : r.rgb}, "no image found");
  return items;
}

}  // namespace

namespace {

Detector open_detector(const DetectRequest& r) {
  DetectorOptions options;
  options.backend = r.backend;
  options.device = r.device;
  options.threads = r.threads;
  options.score_threshold = r.nms.score_threshold;
  options.iou_threshold = r.nms.iou_threshold;
  options.max_detections = r.nms.max_detections;
  return Detector::open(r.model, options);
}

// The picture of one image with its boxes: OUT itself for one image, else OUT/<stem>.detections.png.
void write_picture(const DetectRequest& r, const DetectReport& report, const Item& item, const cv::Mat& bgr_in,
                   const std::vector<eval::CocoDetection>& detections) {
  cv::Mat bgr = bgr_in.clone();
  draw(bgr, report, detections);
  const fs::path file =
      report.single ? fs::path(r.out) : fs::path(r.out) / (item.rgb.stem().string() + ".detections.png");
  if (!cv::imwrite(file.string(), bgr)) fail({file.string()}, "cannot write the picture");
}

// --json: the detections as COCO results (one image: with its record), and the images beside them.
void write_results(const DetectRequest& r, const DetectReport& report) {
  std::vector<eval::CocoDetection> all;
  std::map<std::int64_t, std::string> file_names, category_names;
  nlohmann::json files = nlohmann::json::array();
  for (const auto& im : report.images) {
    all.insert(all.end(), im.detections.begin(), im.detections.end());
    file_names[im.id] = im.file_name;
    files.push_back(
        {{"id", im.id}, {"file_name", im.file_name}, {"rgb", im.rgb.string()}, {"depth", im.depth.string()}});
  }
  for (std::size_t k = 0; k < report.category_ids.size(); ++k)
    category_names[report.category_ids[k]] = report.category_names[k];
  auto results = eval::coco_results_json(all, file_names, category_names);
  if (report.single) {
    write_json_atomic(r.json, {{"image", files[0]}, {"detections", results}});
  } else {
    write_json_atomic(r.json, results);
    write_json_atomic(fs::path(r.json).replace_extension(".images.json"), files);
  }
}

// The latency at quantile q of the sorted `ms`.
double quantile_ms(const std::vector<double>& ms, double q) {
  return ms[std::min(ms.size() - 1, static_cast<std::size_t>(q * static_cast<double>(ms.size())))];
}

}  // namespace

DetectReport run_detect(const DetectRequest& r, std::ostream& log) {
  if (r.rgb.empty() == r.list.empty()) fail("give --rgb IMG|DIR or --list FILE");
  auto detector = open_detector(r);
  DetectReport report;
  report.category_ids = detector.metadata().category_ids;
  report.category_names = detector.metadata().category_names;
  report.backend = detector.backend();
  const bool needs_depth = detector.needs_depth();
  const auto items = inputs(r, report.single);
  std::optional<CocoIds> coco_ids;
  if (!r.coco.empty()) coco_ids = read_coco_ids(r.coco);
  // Names are relative to the --rgb folder; one image and a list's lines are named by file name.
  const fs::path rgb_root = r.list.empty() && !report.single ? fs::path(r.rgb) : fs::path();
  std::size_t without_depth = 0;
  if (!report.single && !r.out.empty()) fs::create_directories(r.out);
  std::vector<double> latency_ms;  // per image: read, letterbox, forward, NMS (not drawing or writing)
  const auto started = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < items.size(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto loaded = load(items[i]);
    if (needs_depth && loaded.depth.empty() && without_depth++ == 0)
      log << "timclr detect: " << items[i].rgb.string() << ": no --depth; the model was trained with depth, which "
          << "is read as 'no reading' everywhere (said once; the images without depth are counted at the end)\n";
    DetectedImage image;
    std::optional<CocoImage> listed;
    if (coco_ids) listed = coco_ids->find(items[i].rgb, rgb_root);
    image.id = listed ? listed->id : static_cast<int>(i) + 1;
    image.detections = run_one(detector, loaded, image.id);
    latency_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    report.detections += image.detections.size();
    if (listed)
      image.file_name = listed->file_name;  // the user's own name, folder included
    else
      image.file_name = rgb_root.empty() ? items[i].rgb.filename().generic_string()
                                         : items[i].rgb.lexically_relative(rgb_root).generic_string();
    image.rgb = items[i].rgb;
    image.depth = items[i].depth;
    if (!r.out.empty()) write_picture(r, report, items[i], loaded.bgr, image.detections);
    report.images.push_back(std::move(image));
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  report.without_depth = without_depth;
  if (without_depth > 1)
    log << "timclr detect: " << without_depth << " of " << items.size() << " images had no depth\n";
  std::sort(latency_ms.begin(), latency_ms.end());
  report.p50_ms = quantile_ms(latency_ms, 0.5);
  report.p99_ms = quantile_ms(latency_ms, 0.99);
  report.threads = detector.threads();
  if (!r.json.empty()) write_results(r, report);
  return report;
}

}  // namespace timclr::deploy
