#pragma once
// The NTU RGB+D catalog: one entry per sample found under a release root, with its files, the
// frame count of each modality, the usable range, and every defect found. Defects are data,
// never exceptions: a long job reads the catalog and skips what it cannot use.
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "libdata/ntu/sample_id.hpp"

namespace timclr::ntu {

// Defect codes, as written in catalog.json ("defects": ["missing-skeleton", ...]).
namespace defect {
inline constexpr const char* kMissingRgb = "missing-rgb";
inline constexpr const char* kMissingDepth = "missing-depth";
inline constexpr const char* kMissingSkeleton = "missing-skeleton";               // no .skeleton file
inline constexpr const char* kListedMissingSkeleton = "listed-missing-skeleton";  // in the official list
inline constexpr const char* kUnreadableRgb = "unreadable-rgb";
inline constexpr const char* kUnreadableSkeleton = "unreadable-skeleton";
inline constexpr const char* kUnreadableDepth = "unreadable-depth";  // first frame not 16-bit 512x424
inline constexpr const char* kDepthGap = "depth-gap";                // a numbered depth frame is absent
inline constexpr const char* kFrameCountMismatch = "frame-count-mismatch";
inline constexpr const char* kEmptySkeletonFrames = "empty-skeleton-frames";  // all-zero / NaN frames
inline constexpr const char* kManyBodies = "more-than-2-bodies";
}  // namespace defect

// Identity of a file as seen when indexed; an entry is reused when all of its files match.
struct FileStamp {
  std::string path;  // relative to the catalog root
  std::int64_t size = -1;
  std::int64_t mtime_ns = -1;
  friend bool operator==(const FileStamp& a, const FileStamp& b) {
    return a.path == b.path && a.size == b.size && a.mtime_ns == b.mtime_ns;
  }
};

struct CatalogEntry {
  SampleId id;
  std::string rgb;                                // relative path of the video, empty when missing
  std::string depth_dir;                          // relative path of the depth frame directory, empty when missing
  std::string depth_pattern = "MDepth-%08d.png";  // or "Depth-%08d.png" for the unmasked release
  std::string skeleton;                           // relative path of the .skeleton file, empty when missing
  long rgb_frames = -1;                           // counted, -1 when unknown (missing / unreadable)
  long depth_frames = -1;
  long skeleton_frames = -1;
  long usable_frames = 0;  // frames [0, usable_frames) exist in RGB and depth (smallest count)
  std::vector<std::string> defects;
  // Why the skeleton file is unreadable ("file:line: reason"), with the unreadable-skeleton defect.
  std::string skeleton_error;
  // Why the depth frames are unreadable ("file: reason"), with the unreadable-depth defect.
  std::string depth_error;
  std::vector<FileStamp> stamps;  // for incremental re-indexing

  bool has_defect(const std::string& code) const;
  // Usable for RGB-D pairs: RGB and depth readable, at least one usable frame.
  bool usable() const { return usable_frames > 0; }
  // Depth frame `index` (0-based) → relative path of its PNG (files are numbered from 1).
  std::string depth_frame_path(long index) const;
};

struct Catalog {
  std::string root;                   // absolute path of the release root
  std::string count_by = "packets";   // RGB frames counted from a verified packet index ("packets") or by "decode"
  std::vector<CatalogEntry> samples;  // sorted by sample id

  nlohmann::json to_json() const;
  static Catalog from_json(const nlohmann::json& j);  // DataError on a malformed catalog
  const CatalogEntry* find(const std::string& sample_id) const;
  // Absolute path of a relative catalog path.
  std::filesystem::path resolve(const std::string& relative) const;
};

}  // namespace timclr::ntu
