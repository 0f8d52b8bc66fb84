// The detector in a camera loop: frames arrive one at a time, as a camera driver (or a ROS 2
// subscription) delivers them; each goes through Detector::detect, and the loop reports its
// sustained rate and per-frame latency.
//
//   rgbd_loop --model detector.onnx --rgb video.avi|RGB_DIR [--depth DEPTH_DIR] [--backend auto]
//             [--frames N] [--print] [--threads N]
//
// --rgb: a video file (or a camera index, e.g. 0) read with cv::VideoCapture, or a folder of
// images read in name order. --depth: a folder of 16-bit PNGs (millimetres, on the colour
// grid), taken in name order, one per frame. --print writes each frame's detections as
// "frame K: N detections" and one "  CLASS SCORE x1 y1 x2 y2" line each.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "liblearn/deploy/detector.hpp"
#ifdef RGBD_LOOP_WITH_TORCH
#include "liblearn/finetune/torch_backend.hpp"
#endif

namespace fs = std::filesystem;

namespace {

std::vector<fs::path> sorted_files(const fs::path& folder) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(folder))
    if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

// Frames in the order a camera gives them.
class FrameSource {
 public:
  explicit FrameSource(const std::string& rgb) {
    if (fs::is_directory(rgb)) {
      files_ = sorted_files(rgb);
    } else if (!rgb.empty() && std::all_of(rgb.begin(), rgb.end(), ::isdigit)) {
      capture_.open(std::stoi(rgb));
    } else {
      capture_.open(rgb);
    }
    if (files_.empty() && !capture_.isOpened()) throw std::runtime_error(rgb + ": cannot open the colour stream");
  }
  bool next(cv::Mat& frame) {
    if (!files_.empty()) {
      if (at_ >= files_.size()) return false;
      frame = cv::imread(files_[at_++].string(), cv::IMREAD_COLOR);
      return !frame.empty();
    }
    return capture_.read(frame) && !frame.empty();
  }

 private:
  std::vector<fs::path> files_;
  std::size_t at_ = 0;
  cv::VideoCapture capture_;
};

}  // namespace

int main(int argc, char** argv) {
  std::string model, rgb, depth;
  long frames = -1;
  bool print = false;
  timclr::deploy::DetectorOptions options;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error(a + ": needs a value");
      return argv[++i];
    };
    if (a == "--model")
      model = value();
    else if (a == "--rgb")
      rgb = value();
    else if (a == "--depth")
      depth = value();
    else if (a == "--backend")
      options.backend = value();
    else if (a == "--device")
      options.device = value();
    else if (a == "--threads")
      options.threads = std::stoi(value());
    else if (a == "--score")
      options.score_threshold = std::stod(value());
    else if (a == "--frames")
      frames = std::stol(value());
    else if (a == "--print")
      print = true;
    else {
      std::cerr << "usage: rgbd_loop --model FILE --rgb VIDEO|DIR|CAMERA [--depth DIR] [--backend auto|opencv|torch] "
                   "[--device cpu|cuda] [--threads N] [--score S] [--frames N] [--print]\n";
      return 2;
    }
  }
  try {
#ifdef RGBD_LOOP_WITH_TORCH
    timclr::learn::register_torch_backend();
#endif
    const auto opened = std::chrono::steady_clock::now();
    auto detector = timclr::deploy::Detector::open(model, options);
    const double open_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - opened).count();
    FrameSource source(rgb);
    const auto depth_files = depth.empty() ? std::vector<fs::path>() : sorted_files(depth);
    std::vector<double> latency_ms;
    std::size_t detections = 0;
    cv::Mat frame;
    const auto started = std::chrono::steady_clock::now();
    for (long k = 0; (frames < 0 || k < frames) && source.next(frame); ++k) {
      cv::Mat depth_mm;
      if (!depth_files.empty()) {
        if (static_cast<std::size_t>(k) >= depth_files.size()) break;  // the depth stream ended
        depth_mm = cv::imread(depth_files[static_cast<std::size_t>(k)].string(), cv::IMREAD_ANYDEPTH);
      }
      const auto t0 = std::chrono::steady_clock::now();
      const auto found = detector.detect(frame, depth_mm);
      latency_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      detections += found.size();
      if (print) {
        std::printf("frame %ld: %zu detections\n", k, found.size());
        for (const auto& d : found)
          std::printf("  %s %.4f %.2f %.2f %.2f %.2f\n",
                      detector.metadata().category_names[static_cast<std::size_t>(d.cls)].c_str(), d.score, d.x1, d.y1,
                      d.x2, d.y2);
      }
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (latency_ms.empty()) throw std::runtime_error(rgb + ": no frame");
    std::vector<double> sorted = latency_ms;
    std::sort(sorted.begin(), sorted.end());
    const auto at = [&](double q) {
      return sorted[std::min(sorted.size() - 1, static_cast<std::size_t>(q * sorted.size()))];
    };
    std::printf(
        "%zu frames, %zu detections, %s backend, %d threads, open %.0f ms: %.1f FPS sustained, latency p50 %.1f ms, "
        "p99 %.1f ms\n",
        latency_ms.size(), detections, detector.backend().c_str(), detector.threads(), open_ms,
        latency_ms.size() / seconds, at(0.5), at(0.99));
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "rgbd_loop: " << e.what() << "\n";
    return 1;
  }
}
