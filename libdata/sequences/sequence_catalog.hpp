#pragma once
// RGB-D sequences of any source (a robot's own recordings, TUM RGB-D, ...): the catalog that
// `timclr sequences index` writes and `timclr pairs build --sequences` reads, beside NTU RGB+D's
// (schemas/sequences.md). A sequence is RGB (a video or numbered frames) plus one 16-bit depth
// PNG per RGB frame, in the units `depth_scale_mm` converts to millimetres, and a registration
// that puts depth on the RGB grid. Everything skipped is listed with its reason: files that
// match nothing, sequences without depth, unreadable or misshapen frames. Indexing a root is
// sequence_index.hpp; a sequence's frames are rgbd/sequence_frames.hpp.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "libdata/ntu/catalog.hpp"
#include "libdata/registration/depth_to_color.hpp"

namespace timclr::sequences {

// How depth pixels land on the RGB grid.
struct Registration {
  // "registered": depth is already on the RGB grid (any size of the same aspect, resized with
  // nearest neighbour); "affine": `affine` maps depth pixels to the source RGB's pixels.
  std::string kind = "registered";
  cv::Matx23d affine = cv::Matx23d::eye();
  std::string from;  // what it came from: "--registered", a --registration or --intrinsics file
  nlohmann::json to_json() const;
  static Registration from_json(const nlohmann::json& j, const std::string& file);
};

// A 2x3 map from depth pixels to RGB pixels, [[a, b, c], [d, e, f]], at `key` of `file`.
// DataError naming both when it is not that shape, holds a non-finite number or is singular.
cv::Matx23d affine_from_json(const nlohmann::json& m, const std::string& file, const std::string& key);

struct Sequence {
  std::string name;                       // the sample id in the pair cache (its folder, or video path, under the root)
  std::string rgb_video;                  // relative to the root; empty when RGB is frames
  std::vector<std::string> rgb_frames;    // relative, in time order (frame layouts)
  std::vector<std::string> depth_frames;  // relative, one per usable RGB frame
  std::vector<double> times;              // seconds of each usable RGB frame (timestamped layouts), else empty
  cv::Size rgb_size, depth_size;
  long frames = 0;                 // usable RGB-D frames: [0, frames)
  std::vector<std::string> notes;  // e.g. "3 RGB frames without depth within 0.02 s left out"
};

struct Skipped {
  std::string path;    // relative to the root
  std::string reason;  // why it is not (part of) a sequence
};

struct SequenceCatalog {
  std::string root;             // absolute
  std::string layout;           // frames | video | tum
  double depth_scale_mm = 1.0;  // millimetres per depth unit (TUM: 0.2, 5000 units per metre)
  Registration registration;
  std::vector<Sequence> sequences;  // usable ones, by name
  std::vector<Skipped> skipped;

  nlohmann::json to_json() const;
  // DataError naming `file` on a malformed catalog.
  static SequenceCatalog from_json(const nlohmann::json& j, const std::string& file = "sequences.json");
  std::filesystem::path resolve(const std::string& relative) const;
  // By name or by sample key.
  const Sequence* find(const std::string& name) const;
  // Digest of what decides the frames' content beside the files: scale and registration
  // (recorded in the pair cache's manifest as its registration).
  std::string digest() const;
};

// A sequence's id in pair shards, whose sample strings hold 20 bytes: its name when that fits,
// else the first 11 bytes, '~' and 8 hex digits of the name's XXH3 digest.
std::string sample_key(const std::string& name);

// The median over the sequences with timestamps of (frames - 1) / (last stamp - first stamp):
// their frame rate, for a Δt given in seconds. 0 when no sequence has stamps.
double median_frame_rate(const SequenceCatalog& catalog);

// The catalog's sequences as the pair planner's entries (ntu::SampleId::named(sample_key),
// usable_frames).
std::vector<ntu::CatalogEntry> plan_entries(const SequenceCatalog& catalog);

// The registration map of a catalog as the warp the loader applies (affine kind).
registration::DepthToColorMap depth_map(const SequenceCatalog& catalog);

}  // namespace timclr::sequences
