#include "libdata/ntu/indexer.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "libdata/core/error.hpp"
#include "libdata/core/progress_sink.hpp"
#include "libdata/depth/depth_frame.hpp"
#include "libdata/ntu/skeleton.hpp"
#include "libdata/video/video_reader.hpp"

namespace timclr::ntu {

namespace fs = std::filesystem;

namespace {

constexpr const char* kRgbDir = "nturgb+d_rgb";
constexpr const char* kMaskedDepthDir = "nturgb+d_depth_masked";
constexpr const char* kDepthDir = "nturgb+d_depth";
constexpr const char* kSkeletonDir = "nturgb+d_skeletons";

FileStamp stamp(const fs::path& root, const std::string& relative, bool with_size) {
  FileStamp s;
  s.path = relative;
  std::error_code ec;
  const fs::path p = root / relative;
  if (with_size) s.size = static_cast<std::int64_t>(fs::file_size(p, ec));
  const auto t = fs::last_write_time(p, ec);
  if (!ec) s.mtime_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
  return s;
}

// Every sample found under the root, with the relative paths of the files that exist.
std::map<std::string, CatalogEntry> discover(const fs::path& root, bool prefer_full_depth,
                                             std::vector<std::string>& ignored) {
  std::map<std::string, CatalogEntry> found;
  auto entry = [&](const std::string& id_text) -> CatalogEntry* {
    const auto id = SampleId::parse(id_text);
    if (!id) return nullptr;  // stray files (README, list files) are not samples
    auto& e = found[id_text];
    e.id = *id;
    return &e;
  };
  std::error_code ec;
  for (const auto& f : fs::directory_iterator(root / kRgbDir, ec)) {
    const std::string name = f.path().filename().string();
    const auto pos = name.find("_rgb.");
    if (!f.is_regular_file()) continue;
    if (auto* e = pos == std::string::npos ? nullptr : entry(name.substr(0, pos))) {
      e->rgb = std::string(kRgbDir) + "/" + name;
    } else {
      ignored.push_back(std::string(kRgbDir) + "/" + name);
    }
  }
  // The preferred release is listed second, so that it wins where a sample has both.
  const std::pair<const char*, const char*> full{kDepthDir, "Depth-%08d.png"},
      masked{kMaskedDepthDir, "MDepth-%08d.png"};
  for (const auto& [dir, pattern] : prefer_full_depth ? std::vector{masked, full} : std::vector{full, masked}) {
    for (const auto& f : fs::directory_iterator(root / dir, ec)) {
      if (!f.is_directory()) continue;
      if (auto* e = entry(f.path().filename().string())) {
        e->depth_dir = std::string(dir) + "/" + f.path().filename().string();
        e->depth_pattern = pattern;
      }
    }
  }
  for (const auto& f : fs::directory_iterator(root / kSkeletonDir, ec)) {
    if (f.path().extension() != ".skeleton") continue;
    if (auto* e = entry(f.path().stem().string()))
      e->skeleton = std::string(kSkeletonDir) + "/" + f.path().filename().string();
  }
  return found;
}

std::vector<FileStamp> stamps_of(const fs::path& root, const CatalogEntry& e) {
  std::vector<FileStamp> s;
  if (!e.rgb.empty()) s.push_back(stamp(root, e.rgb, true));
  if (!e.depth_dir.empty()) s.push_back(stamp(root, e.depth_dir, false));  // a directory's mtime moves with its files
  if (!e.skeleton.empty()) s.push_back(stamp(root, e.skeleton, true));
  return s;
}

void index_rgb(const fs::path& root, CatalogEntry& e, CountBy count_by) {
  if (e.rgb.empty()) return e.defects.push_back(defect::kMissingRgb);
  try {
    const std::string path = (root / e.rgb).string();
    if (count_by == CountBy::kDecode) {
      e.rgb_frames = video::VideoReader(path).count_frames();
    } else {
      // A packet count is a frame count only when the timestamps check out (one frame per
      // stamped, non-discarded packet); otherwise count by decoding this one video.
      const video::VideoInfo info = video::probe_video(path);
      e.rgb_frames = info.index_verified ? info.presented : video::VideoReader(path).count_frames();
    }
    if (e.rgb_frames <= 0) {
      e.rgb_frames = -1;
      e.defects.push_back(defect::kUnreadableRgb);
    }
  } catch (const DataError&) {
    e.defects.push_back(defect::kUnreadableRgb);
  }
}

// Returns the number of leading frames present without a gap.
long index_depth(const fs::path& root, CatalogEntry& e) {
  if (e.depth_dir.empty()) {
    e.defects.push_back(defect::kMissingDepth);
    return 0;
  }
  const std::string prefix = e.depth_pattern.substr(0, e.depth_pattern.find('%'));
  std::set<long> numbers;
  std::error_code ec;
  for (const auto& f : fs::directory_iterator(root / e.depth_dir, ec)) {
    const std::string name = f.path().filename().string();
    if (name.rfind(prefix, 0) != 0 || f.path().extension() != ".png") continue;
    try {
      numbers.insert(std::stol(name.substr(prefix.size())));
    } catch (const std::invalid_argument&) {  // MDepth-abc.png: not a frame of the sample
    } catch (const std::out_of_range&) {
    }
  }
  if (ec) {
    e.defects.push_back(defect::kUnreadableDepth);
    e.depth_error = (root / e.depth_dir).string() + ": cannot list the folder (" + ec.message() + ")";
    return 0;
  }
  if (numbers.empty()) {
    e.defects.push_back(defect::kMissingDepth);
    return 0;
  }
  e.depth_frames = *numbers.rbegin();
  long contiguous = 0;
  while (numbers.count(contiguous + 1)) ++contiguous;
  if (contiguous != e.depth_frames || static_cast<long>(numbers.size()) != e.depth_frames)
    e.defects.push_back(defect::kDepthGap);
  try {
    depth::read_depth_frame(root / e.depth_frame_path(0), e.id.str(), 0);
  } catch (const DataError& error) {
    e.defects.push_back(defect::kUnreadableDepth);
    e.depth_error = error.what();
    if (std::string(error.what()).find("expected 512x424") != std::string::npos)
      e.depth_error +=
          " (NTU RGB+D depth is the Kinect v2's raw 512x424 map, registered here to the RGB; depth "
          "already on the RGB grid is a `timclr sequences index --registered` source)";
    return 0;
  }
  return contiguous;
}

void index_skeleton(const fs::path& root, CatalogEntry& e) {
  if (e.skeleton.empty()) return e.defects.push_back(defect::kMissingSkeleton);
  try {
    const SkeletonSequence seq = read_skeleton(root / e.skeleton);
    e.skeleton_frames = static_cast<long>(seq.frames.size());
    bool empty = false, many = false;
    for (const auto& f : seq.frames) {
      many |= f.bodies.size() > 2;
      for (const auto& b : f.bodies) empty |= b.is_empty();
    }
    if (empty) e.defects.push_back(defect::kEmptySkeletonFrames);
    if (many) e.defects.push_back(defect::kManyBodies);
  } catch (const DataError& error) {
    e.defects.push_back(defect::kUnreadableSkeleton);
    e.skeleton_error = error.what();
  }
}

void index_entry(const fs::path& root, CatalogEntry& e, CountBy count_by) {
  e.defects.clear();
  e.skeleton_error.clear();
  index_rgb(root, e, count_by);
  const long depth_usable = index_depth(root, e);
  index_skeleton(root, e);
  e.usable_frames = e.rgb_frames > 0 ? std::min(e.rgb_frames, depth_usable) : 0;
  std::vector<long> counts;
  for (long c : {e.rgb_frames, e.depth_frames, e.skeleton_frames})
    if (c >= 0) counts.push_back(c);
  if (!counts.empty() &&
      *std::min_element(counts.begin(), counts.end()) != *std::max_element(counts.begin(), counts.end()))
    e.defects.push_back(defect::kFrameCountMismatch);
}

}  // namespace

std::vector<std::string> read_missing_skeleton_list(const fs::path& path) {
  std::ifstream in(path);
  if (!in) fail(Where(path.string()), "cannot open missing-skeleton list");
  std::vector<std::string> ids;
  std::string line;
  for (int n = 0; std::getline(in, line); ++n) {
    if (n < 3) continue;  // the official lists start with 3 header lines
    line.erase(std::remove_if(line.begin(), line.end(), [](unsigned char c) { return std::isspace(c); }), line.end());
    if (SampleId::parse(line)) ids.push_back(line);
  }
  return ids;
}

Catalog index_catalog(const IndexOptions& o, IndexStats* stats) {
  o.filter.validate();
  const bool any = fs::is_directory(o.root / kRgbDir) || fs::is_directory(o.root / kMaskedDepthDir) ||
                   fs::is_directory(o.root / kDepthDir) || fs::is_directory(o.root / kSkeletonDir);
  if (!any)
    fail(Where(o.root.string()),
         "not an NTU RGB+D root: none of nturgb+d_rgb/, nturgb+d_depth_masked/, "
         "nturgb+d_depth/, nturgb+d_skeletons/ is there");
  const fs::path root = fs::canonical(o.root);
  std::set<std::string> listed;
  if (!o.missing_skeletons.empty())
    for (auto& id : read_missing_skeleton_list(o.missing_skeletons)) listed.insert(id);

  Catalog catalog;
  catalog.root = root.string();
  catalog.count_by = o.count_by == CountBy::kDecode ? "decode" : "packets";
  IndexStats local;
  for (auto& [id, e] : discover(root, o.prefer_full_depth, local.ignored))
    if (o.filter.accepts(e.id)) catalog.samples.push_back(std::move(e));

  local.samples = catalog.samples.size();
  std::atomic<std::size_t> reused{0};
  ProgressReport progress(o.progress, "ntu index", catalog.samples.size(), "samples");
  tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, catalog.samples.size(), [&](std::size_t i) {
      CatalogEntry& e = catalog.samples[i];
      e.stamps = stamps_of(root, e);
      const bool comparable =
          o.previous && o.previous->root == catalog.root && o.previous->count_by == catalog.count_by;
      const CatalogEntry* old = comparable ? o.previous->find(e.id.str()) : nullptr;
      if (old && old->stamps == e.stamps && old->rgb == e.rgb && old->depth_dir == e.depth_dir &&
          old->skeleton == e.skeleton) {
        e = *old;
        ++reused;
      } else {
        index_entry(root, e, o.count_by);
      }
      // The official list is applied on every run (it is not a file of the sample).
      e.defects.erase(std::remove(e.defects.begin(), e.defects.end(), std::string(defect::kListedMissingSkeleton)),
                      e.defects.end());
      if (listed.count(e.id.str())) e.defects.push_back(defect::kListedMissingSkeleton);
      progress.advance();
    });
  });
  progress.finish();
  local.reused = reused;
  local.indexed = local.samples - local.reused;
  if (stats) *stats = local;
  return catalog;
}

std::string defect_summary(const Catalog& catalog) {
  std::map<std::string, std::vector<std::string>> by_code;
  std::size_t usable = 0;
  for (const auto& e : catalog.samples) {
    usable += e.usable();
    for (const auto& d : e.defects) by_code[d].push_back(e.id.str());
  }
  std::ostringstream out;
  out << catalog.samples.size() << " samples, " << usable << " usable for RGB-D pairs\n";
  if (by_code.empty()) return out.str() + "no defects\n";
  out << "defect                    samples  examples\n";
  for (const auto& [code, ids] : by_code) {
    char line[64];
    std::snprintf(line, sizeof line, "%-25s %7zu  ", code.c_str(), ids.size());
    out << line;
    for (std::size_t i = 0; i < std::min<std::size_t>(3, ids.size()); ++i) out << (i ? ", " : "") << ids[i];
    out << (ids.size() > 3 ? ", ..." : "") << "\n";
  }
  bool depth_shown = false, skeleton_shown = false;
  for (const auto& e : catalog.samples) {
    if (!depth_shown && !e.depth_error.empty()) {
      out << "unreadable-depth, first: " << e.depth_error << "\n";
      depth_shown = true;
    }
    if (!skeleton_shown && !e.skeleton_error.empty()) {
      out << "unreadable-skeleton, first: " << e.skeleton_error << "\n";
      skeleton_shown = true;
    }
  }
  return out.str();
}

}  // namespace timclr::ntu
