#pragma once
// The factor sidecar: timclr_factors.json at a dataset root, written by generators that record
// what makes each image and box hard (`synth people`), in any release format. Every importer
// attaches it to the unified record: images matched by RGB path, boxes by position (the sidecar
// box of the same image with the highest IoU, at least 0.9), so that formats which cannot hold
// the factors themselves (YOLO txt, VOC XML, OpenCV YAML) still carry them.
//
// {"format": "timclr-factors", "version": 1,
//  "images": [{"rgb": "Images_RGB/x.png", "factors": {...},
//              "boxes": [{"bbox": [x, y, w, h], "factors": {...}}]}]}
#include "libdata/annotations/formats/importer.hpp"

namespace timclr::annotations {

inline constexpr const char* kFactorSidecar = "timclr_factors.json";

// Writes every image's and box's factors of `dataset`.
void write_factor_sidecar(const fs::path& path, const Dataset& dataset);

// Attaches <root>/timclr_factors.json when it exists (a note in the report says how many images
// and boxes got factors; boxes without a match are listed as warnings). DataError naming the
// file and JSON path when it is malformed.
void attach_factor_sidecar(ImportResult& result);

}  // namespace timclr::annotations
