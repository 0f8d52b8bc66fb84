#pragma once
// RGB-D sequences of any source (a robot's own recordings, TUM RGB-D, ...): the catalog that
// `timclr sequences index` writes and `timclr pairs build --sequences` reads, beside NTU RGB+D's
// (schemas/sequences.md). A sequence is RGB (a video or numbered frames) plus one 16-bit depth
// PNG per RGB frame, in the units `depth_scale_mm` converts to millimetres, and a registration
// that puts depth on the RGB grid. Everything skipped is listed with its reason: files that
// match nothing, sequences without depth, unreadable or misshapen frames.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "libdata/core/progress_sink.hpp"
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

struct IndexOptions {
  std::filesystem::path root;
  std::string layout = "frames";  // frames | video | tum
  // Globs (`*`, `?`, `[...]`, `{a,b}`). frames: relative to a sequence folder, every folder
  // holding matches is a sequence. video: relative to the root, every match is a sequence, and
  // the depth glob may use {dir} (the video's folder) and {stem} (its name without extension and
  // a trailing "_rgb"). tum: unused (rgb.txt and depth.txt name the files). Empty: the layout's.
  std::string rgb_glob, depth_glob;
  double depth_scale_mm = 0;  // 0: the layout's default (1; TUM 0.2)
  bool registered = false;
  std::filesystem::path registration_file;  // {"depth_to_rgb": [[a, b, c], [d, e, f]]}
  std::filesystem::path intrinsics_file;    // {"rgb": {fx, fy, cx, cy}, "depth": {fx, fy, cx, cy}}
  double max_time_difference = 0.02;        // seconds between associated RGB and depth stamps (tum)
  int threads = 0;
  ProgressSink* progress = nullptr;
};

// The layouts' default globs, for --help and the docs.
std::string default_rgb_glob(const std::string& layout);
std::string default_depth_glob(const std::string& layout);

// Indexes a root. DataError (naming the flag) on bad options, an unreadable root or a
// registration file that does not parse; sequences that cannot be used are skipped, with reasons.
SequenceCatalog index_sequences(const IndexOptions& options);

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

// A depth frame of `sequence` in millimetres on an RGB grid of `size` (the working size of the
// source RGB): scaled by depth_scale_mm (0 stays "no reading"), then registered. DataError
// naming the file and frame when it is missing, unreadable or not 16-bit.
cv::Mat depth_on_rgb_grid(const SequenceCatalog& catalog, const Sequence& sequence, long frame, cv::Size size);

// `pattern` (with {a,b} alternatives) matches `text`; `*` does not cross '/' unless `slashes`.
bool glob_match(const std::string& pattern, const std::string& text, bool slashes = false);

}  // namespace timclr::sequences
