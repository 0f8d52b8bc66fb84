#pragma once
// Exporters to what the rest of the field reads. Both write through temporary names.
#include "libdata/annotations/dataset.hpp"

namespace timclr::annotations {

// <dir>/annotations.json: COCO with ids from 1, area = w*h, iscrowd 0/1, categories from 1;
// file_name and depth_file relative to the dataset root (`info.root` holds the root), plus
// timclr's `sequence` and `tags` per image. Returns the file written.
fs::path export_coco(const Dataset& dataset, const fs::path& dir);

// <dir>/classes.txt, <dir>/labels/<stem>.txt ("class cx cy w h", normalised, %.6f; an empty file
// for an image without boxes), <dir>/images.txt (absolute RGB paths). DataError when two images
// share a file stem (their label files would collide).
void export_yolo(const Dataset& dataset, const fs::path& dir);

}  // namespace timclr::annotations
