// timclr detect: a trained MYOLOv4 on RGB(-D) images (the job: liblearn/deploy/detect_job.hpp).
// Built into timclr-learn (every backend), or, in a TIMCLR_DEPLOY_ONLY build, into timclr itself
// (OpenCV DNN on ONNX exports; no libtorch).
#include <iomanip>
#include <iostream>

#include <nlohmann/json.hpp>

#include "libdata/core/error.hpp"
#include "liblearn/deploy/detect_job.hpp"
#ifdef TIMCLR_HAS_LEARN
#include "liblearn/finetune/torch_backend.hpp"
#endif
#include "tools/cli.hpp"

namespace timclr::cli {

int detect(int argc, char** argv) {
  deploy::DetectRequest r;
  std::string model;
  double score = 0, iou = 0;
  int max_det = 0;
  po::options_description options("options");
  options.add_options()("model", po::value(&model)->required(),
                        "a finetune run directory, a `finetune export` file (.pt) or an ONNX export (.onnx)")(
      "backend", po::value(&r.backend)->default_value("auto"),
      "auto (by --model: .onnx -> opencv, else torch) | torch (libtorch) | opencv (OpenCV DNN, ONNX only)")(
      "device", po::value(&r.device)->default_value("cpu"), "cpu | cuda")("rgb", po::value(&r.rgb),
                                                                          "an RGB image, or a folder of them")(
      "depth", po::value(&r.depth), "its 16-bit depth PNG (mm, on the RGB grid), or a folder with the same file names")(
      "list", po::value(&r.list), "a file of lines 'RGB [DEPTH]' (instead of --rgb)")(
      "out", po::value(&r.out), "one image: the picture with boxes (PNG); several: a folder for the pictures")(
      "json", po::value(&r.json),
      "one image: the image and its detections; several: a COCO results JSON, and beside it "
      "NAME.images.json listing every image (id, file_name, rgb, depth), images without detections included")(
      "coco", po::value(&r.coco),
      "your COCO file of these images: the results take its image ids and file names (matched by file_name, "
      "then by the name's last part)")(
      "score",
      po::value(&score)->default_value(deploy::NmsConfig::detection().score_threshold,
                                       nlohmann::json(deploy::NmsConfig::detection().score_threshold).dump()),
      "score threshold (objectness x class)")(
      "iou",
      po::value(&iou)->default_value(deploy::NmsConfig::detection().iou_threshold,
                                     nlohmann::json(deploy::NmsConfig::detection().iou_threshold).dump()),
      "NMS IoU threshold")(
      "max-det", po::value(&max_det)->default_value(static_cast<int>(deploy::NmsConfig::detection().max_detections)),
      "detections kept per image")("threads", po::value(&r.threads)->default_value(0),
                                   "the backend's threads (0 = one per core)");
  auto parsed =
      parse(argc, argv,
            "timclr detect --model RUN_DIR|detector.pt|detector.onnx --rgb IMG [--depth DEPTH] [--out vis.png] [--json "
            "out.json] "
            "[--coco annotations.json]\n"
            "       timclr detect --model RUN_DIR (--rgb DIR [--depth DIR] | --list FILE) --json results.json "
            "[--coco annotations.json] [--out DIR]",
            options);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    // Written as what lies inside each range: NaN fails every comparison, so it is refused too.
    if (!(score >= 0 && score <= 1)) fail("--score " + std::to_string(score) + ": expected a number in [0, 1]");
    if (!(iou > 0 && iou <= 1)) fail("--iou " + std::to_string(iou) + ": expected a number in (0, 1]");
    if (max_det < 1) fail("--max-det " + std::to_string(max_det) + ": expected at least 1");
    if (r.threads < 0 || r.threads > 1024) fail("--threads " + std::to_string(r.threads) + ": expected 0..1024");
    r.model = model;
    r.nms.score_threshold = score;
    r.nms.iou_threshold = iou;
    r.nms.max_detections = max_det;
#ifdef TIMCLR_HAS_LEARN
    learn::register_torch_backend();
#endif
    const auto report = deploy::run_detect(r, std::cerr);
    if (report.single) {
      const auto& im = report.images.front();
      std::cout << im.rgb.string() << ": " << im.detections.size() << " detections\n";
      for (const auto& d : im.detections)
        std::cout << "  " << report.category_name(d.category_id) << " " << std::fixed << std::setprecision(3) << d.score
                  << " at x " << d.box.x << " y " << d.box.y << " w " << d.box.w << " h " << d.box.h << "\n";
    } else {
      std::cout << report.images.size() << " images, " << report.detections << " detections; " << std::fixed
                << std::setprecision(1) << report.images.size() / report.seconds
                << " FPS sustained (everything, drawing and writing included), latency p50 " << report.p50_ms
                << " ms, p99 " << report.p99_ms << " ms per image (read, letterbox, forward, NMS), " << report.backend
                << " backend, " << report.threads << " threads\n";
    }
    return 0;
  });
}

}  // namespace timclr::cli
