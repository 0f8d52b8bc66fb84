#pragma once
// Detection shards: one split of a dataset letterboxed to a square and stored in HDF5 for the
// detector's loader. Layout of each det-NNNNN.h5 (h5py reads it unaided):
//   /rgb        uint8  [N, S, S, 3]  RGB order, letterboxed (bilinear), padding 114 grey
//   /depth      uint16 [N, S, S]     millimetres on the RGB grid, same letterbox, nearest-neighbour,
//                                    padding 0 (= no reading)
//   /letterbox  float64 [N, 3]       scale, pad_x, pad_y: shard = source * scale + pad
//   /source     int32  [N, 3]        image id in dataset.json, source width, source height
//   /box_start  int64  [N], /box_count int32 [N]   each image's rows in the box tables
//   /boxes      float32 [M, 4]       x, y, w, h in shard pixels
//   /box_category int32 [M]          category id (dataset.json's)
//   /box_crowd  uint8  [M]           COCO's iscrowd (1: a crowd region, ignored by training and
//                                    scored by pycocotools' crowd rules)        (format_version 2)
//   /box_area   float64 [M]          COCO's area in source pixels (w * h when the source had
//                                    none): it decides the COCO area ranges    (format_version 2)
//   attributes: format_version (2; readers also take 1, without the two crowd tables), size,
//               dataset, split
// Shards are written under a temporary name and renamed when complete; <out>/manifest.json lists
// them with image and box counts and XXH3-128 digests, and is written last.
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "libdata/annotations/dataset.hpp"
#include "libdata/annotations/formats/importer.hpp"

namespace timclr::shards {

// The version this timclr writes (file attribute and manifest). Version 1 (no box_crowd, no
// box_area: no crowds, area w * h) is still read.
inline constexpr std::int64_t kDetectionShardWriteVersion = 2;

struct DetectionShardOptions {
  std::string split;  // images tagged split:<split>; empty = all images
  // A label budget: > 0 keeps the first `images` of the selected images in one fixed order (by a
  // keyed hash of each image's RGB path under `order_seed`), so budgets of one seed are nested
  // (the 16 are among the 40) and the same on every machine. DataError when fewer are there.
  std::size_t images = 0;
  std::uint64_t order_seed = 0;
  int size = 416;
  int images_per_shard = 512;
  int deflate = 1;
};

struct DetectionShardSummary {
  std::size_t shards = 0, images = 0, boxes = 0;
  std::vector<annotations::SkippedFile> skipped;  // images that could not be read (recorded, the job goes on)
  // Depth images of another size than their RGB, resized (nearest neighbour) onto the RGB grid:
  // how many, and the first one's size and factor, for the job's note.
  std::size_t depth_resized = 0;
  std::string depth_resized_example;  // "FILE: 320x240 -> 640x480 (x2)"
};

// Writes the shards and manifest into `out`. DataError when no image could be written.
DetectionShardSummary write_detection_shards(const annotations::Dataset& dataset, const std::filesystem::path& out,
                                             const DetectionShardOptions& options);

struct DetectionVerifyReport {
  std::vector<std::string> problems;  // one line each, naming the file
  std::int64_t shards = 0, images = 0, boxes = 0;
  bool ok() const { return problems.empty(); }
};

// True when `dir` holds a manifest.json of kind "detection-shards".
bool is_detection_shard_folder(const std::filesystem::path& dir);
// Checks a folder written by write_detection_shards: every listed shard present with its digest,
// its size attribute and its image and box counts as the manifest says, and the totals. Never
// throws for a bad folder: every problem goes in the report.
DetectionVerifyReport verify_detection_shards(const std::filesystem::path& dir);

}  // namespace timclr::shards
