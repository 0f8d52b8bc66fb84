#pragma once
// The release-format writers of the people set (not part of the public API): folder names per
// format, annotation files through the fixture writers of `synth ma|iod|voc|yolo|coco`, and the
// factor sidecar that `labels import` reads back.
#include <string>

#include "libdata/annotations/dataset.hpp"

namespace timclr::synth::people_detail {

struct PeopleLayout {
  std::string format, rgb_dir, depth_dir, jet_dir;  // jet_dir empty: no colour-mapped depth
};
// DataError listing the formats when `format` is not one.
const PeopleLayout& people_layout(const std::string& format);

// Writes the annotation files and timclr_factors.json of `truth`
// (images and depth already written) under truth.root.
void write_people_annotations(const PeopleLayout& layout, const annotations::Dataset& truth);

}  // namespace timclr::synth::people_detail
