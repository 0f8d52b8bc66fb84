#include "libdata/pipeline/sequence_frame_loader.hpp"

#include <map>
#include <memory>

#include "libdata/core/error.hpp"
#include "libdata/rgbd/sequence_frames.hpp"

namespace timclr::pipeline {

FrameLoader sequence_frame_loader(const sequences::SequenceCatalog& catalog) {
  // By sample key, built once: a lookup per sample must not hash every sequence's name again.
  auto by_key = std::make_shared<std::map<std::string, const sequences::Sequence*>>();
  for (const auto& s : catalog.sequences) (*by_key)[sequences::sample_key(s.name)] = &s;
  return [&catalog, by_key](const ntu::CatalogEntry& entry, const std::vector<long>& indices, cv::Size size) {
    const auto it = by_key->find(entry.id.str());
    if (it == by_key->end()) fail(Where::in_sample(entry.id.str()), "not in the sequence catalog");
    return rgbd::load_sequence_frames(catalog, *it->second, indices, size);
  };
}

cv::Size sequence_frame_size(const sequences::SequenceCatalog& catalog, int height) {
  if (catalog.sequences.empty()) fail("the sequence catalog holds no usable sequence");
  return rgbd::working_size(height, catalog.sequences.front().rgb_size);
}

}  // namespace timclr::pipeline
