#pragma once
// Detection-dataset fixture generators (MA, IOD, VOC, YOLO, COCO), beside the NTU one
// (ntu_synth.hpp): each writes a small dataset tree in the exact on-disk form of its source
// (schemas/source-formats.md, quirks included) and returns the ground truth as the importer should
// produce it. They stay in namespace annotations: what they return is an annotations::Dataset.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "libdata/annotations/dataset.hpp"

namespace timclr::annotations {

struct SynthOptions {
  fs::path out;
  int images = 12;
  std::uint64_t seed = 1;
  bool write_images = true;  // false: annotation files and lists only (benchmarks)
  bool full_hd = false;      // iod: Images/ at 1920x1080 instead of ImagesQhd/ at 960x540
  int max_figures = 3;       // figures per frame cycle through 1..max_figures (some frames get none)
};

// MA: Images_RGB, Images_Depth (16-bit), Images_DepthJet, Annotations_RGB/*.yml (OpenCV YAML,
// frames without `object`, depth -1, old `pedestrian` names), ImageSets (TestSet1, TestSet2_seq1..4,
// TrainSet_RGB, TrainSet_DepthJet), camera_calibration.txt. 960x540, seven sequences.
Dataset synth_ma(const SynthOptions& options);
// IOD: Images/ or ImagesQhd/, Depth/, DepthJet[Qhd]/, Annotations/*.yml with FULL-HD coordinates,
// ImageSets/seq0..3.txt.
Dataset synth_iod(const SynthOptions& options);
// USAR-like body parts (arm foot hand head leg torso), 640x480, ImageSets/TS1..TS3.txt (TS3 dim):
// Pascal VOC (JPEGImages/, Depth/, Annotations/*.xml, 1-based inclusive corners) ...
Dataset synth_voc(const SynthOptions& options);
// ... YOLO (images/, depth/, labels/*.txt "cls cx cy w h" normalised, classes.txt) ...
Dataset synth_yolo(const SynthOptions& options);
// ... and COCO (images/, depth/, annotations.json with a `depth_file` per image).
Dataset synth_coco(const SynthOptions& options);

using SynthFunction = Dataset (*)(const SynthOptions&);
struct Synthesizer {
  const char* name;
  SynthFunction run;
};
// The table of generators by source format name (ma, iod, voc, yolo, coco).
const std::vector<Synthesizer>& synthesizers();

}  // namespace timclr::annotations
