#pragma once
// `timclr detect`: a trained MYOLOv4 on a user's RGB(-D) image files, through the deploy API
// (detector.hpp), so it builds without libtorch (TIMCLR_DEPLOY_ONLY: the opencv backend alone).
// The caller registers the backends beyond opencv (learn::register_torch_backend()).
//   one image      its boxes drawn into a PNG (--out) and, in JSON (--json), the image (id,
//                  file_name, rgb, depth) with its detections
//   a folder, or a list file of lines 'RGB [DEPTH]'
//                  a COCO results JSON (--json), RESULTS.images.json listing every image (id,
//                  file_name, rgb, depth), one picture per image under --out
// Image ids and file names are those of the user's own COCO file (--coco, matched by file_name,
// then by the name's last part where that is unique; the file_name written back is the COCO
// file's, folder included), else 1-based positions in sorted / listed order and the name relative
// to the --rgb folder (one image, a list's line: the file's name). Every detection carries its
// image's file_name. Images are letterboxed as detection shards are (augment/letterbox.hpp) and
// each box mapped back to source pixels: the deploy API's rules (liblearn/deploy/detector.hpp),
// which runs the network with the backend --backend names (a run directory or .pt: libtorch; an
// .onnx: OpenCV DNN).
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include "libdata/eval/coco_evaluator.hpp"
#include "liblearn/deploy/postprocess.hpp"

namespace timclr::deploy {

struct DetectRequest {
  std::filesystem::path model;  // a finetune run directory, a `finetune export` .pt or an ONNX export
  std::string rgb;              // an image or a folder (or empty, with `list`)
  std::string depth;            // its depth PNG, or a folder with the same file names
  std::string list;             // a file of lines 'RGB [DEPTH]', relative to the file's folder
  std::string coco;             // a COCO file listing the images: their ids and file names
  std::string out;              // one image: the PNG; several: the folder for the pictures
  std::string json;             // one image: its detections; several: COCO results
  NmsConfig nms = NmsConfig::detection();
  int threads = 0;               // the backend's threads, 0 = one per core
  std::string backend = "auto";  // deploy::DetectorOptions::backend: auto | torch | opencv
  std::string device = "cpu";    // cpu | cuda
};

struct DetectedImage {
  int id = 0;
  std::string file_name;
  std::filesystem::path rgb, depth;
  std::vector<eval::CocoDetection> detections;
};

struct DetectReport {
  bool single = false;  // one image given (not a folder or a list)
  std::vector<DetectedImage> images;
  std::vector<std::string> category_names;  // by the run's category order
  std::vector<int> category_ids;
  std::size_t detections = 0;
  double seconds = 0;             // everything, reading, drawing and writing included
  double p50_ms = 0, p99_ms = 0;  // per image: read, letterbox, forward, NMS
  int threads = 0;
  std::string backend;            // which ran the network (torch, opencv)
  std::size_t without_depth = 0;  // images a depth model read without depth (said once, counted)
  // The category's name, or its id as text for an id the run does not know.
  std::string category_name(std::int64_t id) const;
};

// Runs the request; notes (images without depth for a depth model: the first named, the rest
// counted at the end) go to `log`. DataError
// naming the file (and the list's line) for a missing or unreadable image, a depth image of
// another size or bit depth, an image the --coco file does not list, a bad list line, no image
// found, or a request that mixes the one-image and many-image forms.
DetectReport run_detect(const DetectRequest& request, std::ostream& log);

}  // namespace timclr::deploy
