#pragma once
// `timclr sequences index`: finds the sequences of a root in one of three layouts (frames,
// video, tum), pairs each RGB frame with its depth frame (by the number in their names, by
// order, or by TUM's timestamps), checks every frame's header, and says how depth lies on the
// RGB grid. Everything it leaves out is listed in the catalog's `skipped`, with the reason.
#include <filesystem>
#include <string>

#include "libdata/core/progress_sink.hpp"
#include "libdata/sequences/sequence_catalog.hpp"

namespace timclr::sequences {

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

}  // namespace timclr::sequences
