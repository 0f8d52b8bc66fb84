#pragma once
// Detection-dataset fixture generators (MA, IOD, VOC, YOLO, COCO), beside the NTU one
// (ntu_synth.hpp): each writes a small dataset tree in the exact on-disk form of its source
// (schemas/source-formats.md, quirks included) and returns the ground truth as the importer should
// produce it. They are in namespace synth with the other generators; what they return is an
// annotations::Dataset.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "libdata/annotations/dataset.hpp"

namespace timclr::synth {

struct DetectionSynthOptions {
  std::filesystem::path out;
  int images = 12;
  std::uint64_t seed = 1;
  bool write_images = true;  // false: annotation files and lists only (benchmarks)
  bool full_hd = false;      // iod: Images/ at 1920x1080 instead of ImagesQhd/ at 960x540
  int max_figures = 3;       // figures per frame cycle through 1..max_figures (some frames get none)
};

// MA: Images_RGB, Images_Depth (16-bit), Images_DepthJet, Annotations_RGB/*.yml (OpenCV YAML,
// frames without `object`, depth -1, old `pedestrian` names), ImageSets (TestSet1, TestSet2_seq1..4,
// TrainSet_RGB, TrainSet_DepthJet), camera_calibration.txt. 960x540, seven sequences.
annotations::Dataset synth_ma(const DetectionSynthOptions& options);
// IOD: Images/ or ImagesQhd/, Depth/, DepthJet[Qhd]/, Annotations/*.yml with FULL-HD coordinates,
// ImageSets/seq0..3.txt.
annotations::Dataset synth_iod(const DetectionSynthOptions& options);
// USAR-like body parts (arm foot hand head leg torso), 640x480, ImageSets/TS1..TS3.txt (TS3 dim):
// Pascal VOC (JPEGImages/, Depth/, Annotations/*.xml, 1-based inclusive corners) ...
annotations::Dataset synth_voc(const DetectionSynthOptions& options);
// ... YOLO (images/, depth/, labels/*.txt "cls cx cy w h" normalised, classes.txt) ...
annotations::Dataset synth_yolo(const DetectionSynthOptions& options);
// ... and COCO (images/, depth/, annotations.json with a `depth_file` per image).
annotations::Dataset synth_coco(const DetectionSynthOptions& options);

struct DetectionSynthesizer {
  const char* name;
  annotations::Dataset (*run)(const DetectionSynthOptions&);
};
// The table of generators by source format name (ma, iod, voc, yolo, coco).
const std::vector<DetectionSynthesizer>& detection_synthesizers();

}  // namespace timclr::synth
