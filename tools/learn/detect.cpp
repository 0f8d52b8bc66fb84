// timclr detect: a trained MYOLOv4 run on RGB(-D) images. One image: boxes drawn into a PNG and
// listed in JSON; a folder or a file list: a COCO results JSON. Its image ids are those of the
// user's own COCO file with --coco (matched by file name), else 1-based positions in sorted /
// listed order; each detection carries its image's file_name, and RESULTS.images.json lists them.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/image_header.hpp"
#include "libdata/shards/detection_shard_writer.hpp"
#include "liblearn/core/runtime.hpp"
#include "liblearn/finetune/detector_eval.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

namespace {

struct Item {
  fs::path rgb, depth;
};

struct Loaded {
  cv::Mat rgb, depth;  // source size: RGB order; CV_16UC1 or empty
};

Loaded load(const Item& item, bool needs_depth) {
  Loaded l;
  // The importers' header checks before any decode: a 12000 x 12000 PNG would take 1 GB.
  check_image_header(item.rgb, Where(item.rgb.string()));
  if (!item.depth.empty()) check_image_header(item.depth, Where(item.depth.string()));
  const cv::Mat bgr = cv::imread(item.rgb.string(), cv::IMREAD_COLOR);
  if (bgr.empty()) fail({item.rgb.string()}, "cannot read the image (missing, or not an image OpenCV decodes)");
  cv::cvtColor(bgr, l.rgb, cv::COLOR_BGR2RGB);
  if (!item.depth.empty()) {
    l.depth = cv::imread(item.depth.string(), cv::IMREAD_ANYDEPTH);
    if (l.depth.empty()) fail({item.depth.string()}, "cannot read the depth image");
    if (l.depth.type() != CV_16UC1) fail({item.depth.string()}, "depth must be a 16-bit PNG of millimetres");
    if (l.depth.size() != l.rgb.size())
      fail({item.depth.string()}, "depth is " + std::to_string(l.depth.cols) + "x" + std::to_string(l.depth.rows) +
                                      " but the RGB image is " + std::to_string(l.rgb.cols) + "x" +
                                      std::to_string(l.rgb.rows) + " (register depth to the RGB grid first)");
  } else if (needs_depth) {
    std::cerr << "timclr detect: " << item.rgb.string() << ": no --depth; the model was trained with depth, which "
              << "is read as 'no reading' everywhere\n";
  }
  return l;
}

std::vector<eval::CocoDetection> run_one(const learn::DetectorRun& run, const Loaded& l, int image_id,
                                         const learn::NmsConfig& nms) {
  const auto lb = annotations::letterbox_for(l.rgb.size(), run.size);
  const cv::Mat rgb = annotations::letterbox_image(l.rgb, run.size, cv::INTER_LINEAR, cv::Scalar::all(114));
  const cv::Mat depth =
      l.depth.empty() ? cv::Mat() : annotations::letterbox_image(l.depth, run.size, cv::INTER_NEAREST, cv::Scalar(0));
  const auto dets = learn::detect_batch(*run.model.ptr(), learn::make_input({rgb}, {depth}, run.input), nms);
  return learn::to_source(dets[0], lb, l.rgb.cols, l.rgb.rows, image_id, run.category_ids);
}

std::string name_of(const learn::DetectorRun& run, std::int64_t category_id) {
  for (std::size_t k = 0; k < run.category_ids.size(); ++k)
    if (run.category_ids[k] == category_id) return run.category_names[k];
  return std::to_string(category_id);
}

void draw(cv::Mat& bgr, const learn::DetectorRun& run, const std::vector<eval::CocoDetection>& dets) {
  const int thick = std::max(1, bgr.cols / 400);
  for (const auto& d : dets) {
    const cv::Rect r(cvRound(d.box.x), cvRound(d.box.y), cvRound(d.box.w), cvRound(d.box.h));
    const cv::Scalar colour(40, 220, 40);
    cv::rectangle(bgr, r, colour, thick);
    std::ostringstream label;
    label << name_of(run, d.category_id) << " " << std::fixed << std::setprecision(2) << d.score;
    int base = 0;
    const double scale = 0.4 + bgr.cols / 1600.0;
    const auto ts = cv::getTextSize(label.str(), cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base);
    const cv::Point at(r.x, std::max(ts.height + 2, r.y - 2));
    cv::rectangle(bgr, at + cv::Point(0, base), at + cv::Point(ts.width, -ts.height - 2), colour, cv::FILLED);
    cv::putText(bgr, label.str(), at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
}

nlohmann::json detection_json(const learn::DetectorRun& run, const eval::CocoDetection& d,
                              const std::string& file_name) {
  return {{"image_id", d.image_id},
          {"file_name", file_name},
          {"category_id", d.category_id},
          {"category", name_of(run, d.category_id)},
          {"bbox", {d.box.x, d.box.y, d.box.w, d.box.h}},
          {"score", d.score}};
}

// A COCO file's image ids by file_name, and by the name's last part when that is unique (a
// folder given to --rgb holds the files, their COCO names may carry a subfolder).
struct CocoIds {
  std::map<std::string, int> by_name, by_base;
  std::set<std::string> ambiguous_base;
  std::string file;
  int id_of(const fs::path& rgb, const fs::path& rgb_root) const {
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
    const auto name = fs::path(im["file_name"].get<std::string>()).lexically_normal().generic_string();
    const int id = im["id"].get<int>();
    ids.by_name[name] = id;
    const auto base = fs::path(name).filename().string();
    if (!ids.by_base.emplace(base, id).second) ids.ambiguous_base.insert(base);
  }
  return ids;
}

bool is_image(const fs::path& p) {
  auto ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp";
}

}  // namespace

int detect(int argc, char** argv) {
  std::string model, rgb, depth, list, out, json, coco;
  double score = 0, iou = 0;
  int max_det = 0, threads = 0;
  po::options_description options("options");
  options.add_options()("model", po::value(&model)->required(), "finetune run directory")(
      "rgb", po::value(&rgb), "an RGB image, or a folder of them")(
      "depth", po::value(&depth), "its 16-bit depth PNG (mm, on the RGB grid), or a folder with the same file names")(
      "list", po::value(&list), "a file of lines 'RGB [DEPTH]' (instead of --rgb)")(
      "out", po::value(&out), "one image: the picture with boxes (PNG); several: a folder for the pictures")(
      "json", po::value(&json), "one image: its detections; several: a COCO results JSON")(
      "coco", po::value(&coco),
      "several: your COCO file of these images; the results take its image ids (matched by file_name)")(
      "score",
      po::value(&score)->default_value(learn::NmsConfig::detection().score_threshold,
                                       nlohmann::json(learn::NmsConfig::detection().score_threshold).dump()),
      "score threshold (objectness x class)")(
      "iou",
      po::value(&iou)->default_value(learn::NmsConfig::detection().iou_threshold,
                                     nlohmann::json(learn::NmsConfig::detection().iou_threshold).dump()),
      "NMS IoU threshold")(
      "max-det", po::value(&max_det)->default_value(static_cast<int>(learn::NmsConfig::detection().max_detections)),
      "detections kept per image")("threads", po::value(&threads)->default_value(0),
                                   "libtorch threads (0 = one per core)");
  auto parsed =
      parse(argc, argv,
            "timclr detect --model RUN_DIR --rgb IMG [--depth DEPTH] [--out vis.png] [--json out.json]\n"
            "       timclr detect --model RUN_DIR (--rgb DIR [--depth DIR] | --list FILE) --json results.json "
            "[--coco annotations.json] [--out DIR]",
            options);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    if (rgb.empty() == list.empty()) fail("give --rgb IMG|DIR or --list FILE");
    // Written as what lies inside each range: NaN fails every comparison, so it is refused too.
    if (!(score >= 0 && score <= 1)) fail("--score " + std::to_string(score) + ": expected a number in [0, 1]");
    if (!(iou > 0 && iou <= 1)) fail("--iou " + std::to_string(iou) + ": expected a number in (0, 1]");
    if (max_det < 1) fail("--max-det " + std::to_string(max_det) + ": expected at least 1");
    if (threads < 0 || threads > 1024) fail("--threads " + std::to_string(threads) + ": expected 0..1024");
    learn::set_threads(threads);
    const auto run = learn::load_detector_run(model, /*fold_bn=*/true);
    learn::NmsConfig nms = learn::NmsConfig::detection();
    nms.score_threshold = score;
    nms.iou_threshold = iou;
    nms.max_detections = max_det;
    const bool needs_depth = run.config.at("modality") != "rgb";
    std::vector<Item> items;
    bool single = false;
    if (!list.empty()) {
      std::ifstream in(list);
      if (!in) fail({list}, "cannot open the list");
      std::string line;
      for (long n = 1; std::getline(in, line); ++n) {
        std::istringstream words(line);
        Item item;
        std::string a, b, extra;
        if (!(words >> a)) continue;
        words >> b;
        if (words >> extra) fail({list + ":" + std::to_string(n)}, "expected 'RGB [DEPTH]'");
        const auto base = fs::path(list).parent_path();
        item.rgb = fs::path(a).is_absolute() ? fs::path(a) : base / a;
        if (!b.empty()) item.depth = fs::path(b).is_absolute() ? fs::path(b) : base / b;
        items.push_back(item);
      }
    } else if (fs::is_directory(rgb)) {
      for (const auto& e : fs::directory_iterator(rgb))
        if (e.is_regular_file() && is_image(e.path())) items.push_back({e.path(), {}});
      std::sort(items.begin(), items.end(), [](const Item& a, const Item& b) { return a.rgb < b.rgb; });
      if (!depth.empty())
        for (auto& item : items) {
          auto d = fs::path(depth) / item.rgb.filename();
          d.replace_extension(".png");
          if (!fs::exists(d)) fail({d.string()}, "no depth image for " + item.rgb.string());
          item.depth = d;
        }
    } else {
      single = true;
      items.push_back({rgb, depth});
    }
    if (items.empty()) fail({!list.empty() ? list : rgb}, "no image found");
    std::optional<CocoIds> coco_ids;
    if (!coco.empty()) {
      if (single) fail("--coco takes ids for a folder or a --list; one image needs none");
      coco_ids = read_coco_ids(coco);
    }
    const fs::path rgb_root = list.empty() ? fs::path(rgb) : fs::path();
    nlohmann::json all = nlohmann::json::array(), files = nlohmann::json::array();
    std::size_t total = 0;
    if (!single && !out.empty()) fs::create_directories(out);
    std::vector<double> latency_ms;  // per image: read, letterbox, forward, NMS (not drawing or writing)
    const auto started = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < items.size(); ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      const auto loaded = load(items[i], needs_depth);
      const int id = coco_ids ? coco_ids->id_of(items[i].rgb, rgb_root) : static_cast<int>(i) + 1;
      const auto dets = run_one(run, loaded, id, nms);
      latency_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      total += dets.size();
      const auto file_name = rgb_root.empty() ? items[i].rgb.filename().generic_string()
                                              : items[i].rgb.lexically_relative(rgb_root).generic_string();
      for (const auto& d : dets) all.push_back(detection_json(run, d, file_name));
      files.push_back(
          {{"id", id}, {"file_name", file_name}, {"rgb", items[i].rgb.string()}, {"depth", items[i].depth.string()}});
      if (single) std::cout << items[i].rgb.string() << ": " << dets.size() << " detections\n";
      for (const auto& d : single ? dets : std::vector<eval::CocoDetection>{})
        std::cout << "  " << name_of(run, d.category_id) << " " << std::fixed << std::setprecision(3) << d.score
                  << " at x " << d.box.x << " y " << d.box.y << " w " << d.box.w << " h " << d.box.h << "\n";
      if (!out.empty()) {
        cv::Mat bgr;
        cv::cvtColor(loaded.rgb, bgr, cv::COLOR_RGB2BGR);
        draw(bgr, run, dets);
        const fs::path file =
            single ? fs::path(out) : fs::path(out) / (items[i].rgb.stem().string() + ".detections.png");
        if (!cv::imwrite(file.string(), bgr)) fail({file.string()}, "cannot write the picture");
      }
    }
    if (!single) {
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      std::sort(latency_ms.begin(), latency_ms.end());
      const auto at = [&](double q) {
        return latency_ms[std::min(latency_ms.size() - 1, static_cast<std::size_t>(q * latency_ms.size()))];
      };
      std::cout << items.size() << " images, " << total << " detections; " << std::fixed << std::setprecision(1)
                << items.size() / seconds << " FPS sustained (everything, drawing and writing included), latency p50 "
                << at(0.5) << " ms, p99 " << at(0.99) << " ms per image (read, letterbox, forward, NMS), "
                << torch::get_num_threads() << " threads\n";
    }
    if (!json.empty()) {
      write_json_atomic(json, single ? nlohmann::json{{"image", files[0]}, {"detections", all}} : all);
      if (!single) write_json_atomic(fs::path(json).replace_extension(".images.json"), files);
    }
    return 0;
  });
}

}  // namespace timclr::cli
