#pragma once
// Building the catalog of an NTU RGB+D release root: find every sample's RGB video, depth frames
// and skeleton, count the frames of each, and record defects. Parallel (TBB), with a progress
// line, and incremental: an entry of `previous` whose files are unchanged (path, size, mtime)
// is reused without opening them.
#include <filesystem>
#include <string>
#include <vector>

#include "libdata/core/progress_sink.hpp"
#include "libdata/ntu/catalog.hpp"
#include "libdata/ntu/filter.hpp"

namespace timclr::ntu {

enum class CountBy {
  kPackets,  // demux the video and count packets with data (no decoding)
  kDecode    // decode every frame (exact for any codec, much slower)
};

struct IndexOptions {
  std::filesystem::path root;
  SampleFilter filter;
  CountBy count_by = CountBy::kPackets;
  std::filesystem::path missing_skeletons;  // official list file(s), optional
  const Catalog* previous = nullptr;        // reuse unchanged entries
  bool prefer_full_depth = false;           // both depth releases there: take nturgb+d_depth, not the masked
  int threads = 0;                          // 0 = all cores
  ProgressSink* progress = nullptr;         // null: silent
};

struct IndexStats {
  std::size_t samples = 0, reused = 0, indexed = 0;
  // Files in nturgb+d_rgb/ whose names are not NTU sample ids (SsssCcccPpppRrrrAaaa_rgb.avi),
  // relative to the root: not samples, reported so that a user's own videos are not lost silently.
  std::vector<std::string> ignored;
};

// DataError when the root has none of the release folders.
Catalog index_catalog(const IndexOptions& options, IndexStats* stats = nullptr);

// The sample ids of an official missing-skeleton list (3 header lines, then one id per line;
// lines that are not sample ids are ignored). DataError naming the file if it cannot be read.
std::vector<std::string> read_missing_skeleton_list(const std::filesystem::path& path);

// A terminal table: each defect code with its count and up to 3 example samples, then the
// first recorded reason of the unreadable-depth and unreadable-skeleton defects.
std::string defect_summary(const Catalog& catalog);

}  // namespace timclr::ntu
