#include "libdata/sequences/sequence_index.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/glob.hpp"
#include "libdata/core/image_header.hpp"
#include "libdata/depth/depth_frame.hpp"
#include "libdata/video/video_reader.hpp"

namespace timclr::sequences {

namespace fs = std::filesystem;
using nlohmann::json;

std::string default_rgb_glob(const std::string& layout) {
  if (layout == "video") return "*.{avi,mp4,mkv,mov,webm}";
  if (layout == "tum") return "";
  return "rgb/*.{png,jpg,jpeg,bmp}";
}

std::string default_depth_glob(const std::string& layout) {
  if (layout == "video") return "{dir}/{stem}_depth/*.png";
  if (layout == "tum") return "";
  return "depth/*.png";
}

namespace {

// The last digit run of a file's stem ("frame_000123" -> 123), or -1.
long frame_number(const std::string& path) {
  const auto stem = fs::path(path).stem().string();
  const auto end = stem.find_last_of("0123456789");
  if (end == std::string::npos) return -1;
  auto begin = end;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(stem[begin - 1]))) --begin;
  if (end - begin > 15) return -1;
  return std::stol(stem.substr(begin, end - begin + 1));
}

std::string parent_of(const std::string& rel, int levels) {
  fs::path p(rel);
  for (int i = 0; i < levels; ++i) p = p.parent_path();
  return p.generic_string();
}

std::string joined(const std::string& dir, const std::string& rest) { return dir.empty() ? rest : dir + "/" + rest; }

int slashes_in(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '/')); }

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
    s.replace(at, from.size(), to);
  return s;
}

// ---- registration -----------------------------------------------------------------------

double positive(const json& j, const char* key, const std::string& file, const std::string& path) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number() || !(j[key].get<double>() > 0) ||
      !std::isfinite(j[key].get<double>()))
    fail({file}, path + "." + key + ": must be a positive number (pixels)");
  return j[key].get<double>();
}

double finite(const json& j, const char* key, const std::string& file, const std::string& path) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number() || !std::isfinite(j[key].get<double>()))
    fail({file}, path + "." + key + ": must be a number (pixels)");
  return j[key].get<double>();
}

Registration registration_of(const IndexOptions& o) {
  const int given =
      (o.registered ? 1 : 0) + (o.registration_file.empty() ? 0 : 1) + (o.intrinsics_file.empty() ? 0 : 1);
  if (given > 1) fail("give one of --registered, --registration FILE and --intrinsics FILE");
  Registration r;
  if (given == 0) {
    if (o.layout == "tum") {
      r.from = "tum (TUM RGB-D's depth is registered to its RGB)";
      return r;
    }
    fail(
        "say how depth lies on the RGB: --registered (depth already on the RGB grid), --registration FILE "
        "(a 2x3 map from depth to RGB pixels) or --intrinsics FILE (both cameras' fx, fy, cx, cy); see "
        "schemas/sequences.md");
  }
  if (o.registered) {
    r.from = "--registered";
    return r;
  }
  r.kind = "affine";
  if (!o.registration_file.empty()) {
    const std::string file = o.registration_file.string();
    const json j = read_json(o.registration_file);
    if (!j.is_object() || !j.contains("depth_to_rgb"))
      fail({file}, "$.depth_to_rgb: missing ([[a, b, c], [d, e, f]] from depth pixels to RGB pixels)");
    r.affine = affine_from_json(j["depth_to_rgb"], file, "$.depth_to_rgb");
    r.from = file;
    return r;
  }
  // Two pinhole cameras looking the same way: x_rgb = fx_rgb / fx_depth (x_depth - cx_depth) + cx_rgb.
  // The baseline between them is left out (a few pixels of parallax at room distances).
  const std::string file = o.intrinsics_file.string();
  const json j = read_json(o.intrinsics_file);
  for (const auto* cam : {"rgb", "depth"})
    if (!j.is_object() || !j.contains(cam)) fail({file}, std::string("$.") + cam + ": missing {fx, fy, cx, cy}");
  const auto& c = j["rgb"];
  const auto& d = j["depth"];
  const double sx = positive(c, "fx", file, "$.rgb") / positive(d, "fx", file, "$.depth");
  const double sy = positive(c, "fy", file, "$.rgb") / positive(d, "fy", file, "$.depth");
  const double cxr = finite(c, "cx", file, "$.rgb"), cyr = finite(c, "cy", file, "$.rgb");
  const double cxd = finite(d, "cx", file, "$.depth"), cyd = finite(d, "cy", file, "$.depth");
  r.affine = cv::Matx23d(sx, 0, cxr - sx * cxd, 0, sy, cyr - sy * cyd);
  r.from = file;
  return r;
}

// ---- layouts ----------------------------------------------------------------------------

struct Candidate {
  std::string name, folder;
  std::string video;
  std::vector<std::string> rgb, depth;
  std::vector<double> rgb_times, depth_times;
};

// Pairs RGB and depth frames of a frame folder: by the number in their names when every file
// has a distinct one, else by order.
void pair_by_number(Candidate& c, Sequence& s) {
  std::map<long, std::string> rgb, depth;
  bool numbered = true;
  for (const auto& f : c.rgb) numbered = numbered && frame_number(f) >= 0 && rgb.emplace(frame_number(f), f).second;
  for (const auto& f : c.depth) numbered = numbered && frame_number(f) >= 0 && depth.emplace(frame_number(f), f).second;
  if (numbered) {
    for (const auto& [n, f] : rgb)
      if (auto d = depth.find(n); d != depth.end()) {
        s.rgb_frames.push_back(f);
        s.depth_frames.push_back(d->second);
      }
  } else {
    const auto n = std::min(c.rgb.size(), c.depth.size());
    s.rgb_frames.assign(c.rgb.begin(), c.rgb.begin() + static_cast<long>(n));
    s.depth_frames.assign(c.depth.begin(), c.depth.begin() + static_cast<long>(n));
  }
  const auto paired = s.rgb_frames.size();
  if (paired < c.rgb.size() || paired < c.depth.size())
    s.notes.push_back(std::to_string(c.rgb.size()) + " RGB and " + std::to_string(c.depth.size()) + " depth frames, " +
                      std::to_string(paired) + " paired by " + (numbered ? "the number in their names" : "order"));
}

// TUM's associate.py: every (rgb, depth) within the limit, closest first, each stamp used once.
void pair_by_time(Candidate& c, Sequence& s, double limit) {
  std::vector<std::tuple<double, std::size_t, std::size_t>> close;
  std::size_t j0 = 0;
  for (std::size_t i = 0; i < c.rgb_times.size(); ++i) {
    while (j0 < c.depth_times.size() && c.depth_times[j0] < c.rgb_times[i] - limit) ++j0;
    for (std::size_t j = j0; j < c.depth_times.size() && c.depth_times[j] <= c.rgb_times[i] + limit; ++j)
      close.emplace_back(std::abs(c.rgb_times[i] - c.depth_times[j]), i, j);
  }
  std::sort(close.begin(), close.end());
  std::vector<long> depth_of(c.rgb.size(), -1);
  std::vector<bool> used(c.depth.size(), false);
  for (const auto& [d, i, j] : close)
    if (depth_of[i] < 0 && !used[j]) depth_of[i] = static_cast<long>(j), used[j] = true;
  for (std::size_t i = 0; i < c.rgb.size(); ++i)
    if (depth_of[i] >= 0) {
      s.rgb_frames.push_back(c.rgb[i]);
      s.depth_frames.push_back(c.depth[static_cast<std::size_t>(depth_of[i])]);
      s.times.push_back(c.rgb_times[i]);
    }
  const auto left = c.rgb.size() - s.rgb_frames.size();
  if (left > 0) {
    std::ostringstream note;
    note << left << " of " << c.rgb.size() << " RGB frames have no depth stamp within " << limit << " s: left out";
    s.notes.push_back(note.str());
  }
}

// A TUM list ("# comment" lines, then "timestamp path" lines), sorted by time.
void read_tum_list(const fs::path& root, const std::string& folder, const char* name, std::vector<std::string>& files,
                   std::vector<double>& times) {
  const fs::path path = root / joined(folder, name);
  std::ifstream in(path);
  if (!in) fail(Where(path.string()), "cannot open");
  std::vector<std::pair<double, std::string>> rows;
  std::string line;
  for (long n = 1; std::getline(in, line); ++n) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream words(line);
    double t = 0;
    std::string file;
    if (!(words >> t >> file) || !std::isfinite(t))
      fail(Where(path.string(), n), "expected 'timestamp filename' (TUM RGB-D's list format)");
    rows.emplace_back(t, joined(folder, file));
  }
  std::sort(rows.begin(), rows.end());
  for (auto& [t, f] : rows) times.push_back(t), files.push_back(std::move(f));
}

std::vector<Candidate> discover(const IndexOptions& o, const fs::path& root, std::vector<Skipped>& skipped) {
  const auto files = files_under(root);
  std::vector<Candidate> out;
  const std::string rgb_glob = o.rgb_glob.empty() ? default_rgb_glob(o.layout) : o.rgb_glob;
  const std::string depth_glob = o.depth_glob.empty() ? default_depth_glob(o.layout) : o.depth_glob;
  const std::string root_name = root.filename().string();
  if (o.layout == "frames") {
    std::map<std::string, Candidate> by_folder;
    const int rk = slashes_in(rgb_glob), dk = slashes_in(depth_glob);
    for (const auto& f : files) {
      if (slashes_in(f) >= rk) {
        const auto folder = parent_of(f, rk + 1);
        const auto rest = folder.empty() ? f : f.substr(folder.size() + 1);
        if (glob_match(rgb_glob, rest)) by_folder[folder].rgb.push_back(f);
      }
    }
    for (const auto& f : files) {
      if (slashes_in(f) < dk) continue;
      const auto folder = parent_of(f, dk + 1);
      const auto rest = folder.empty() ? f : f.substr(folder.size() + 1);
      if (auto it = by_folder.find(folder); it != by_folder.end() && glob_match(depth_glob, rest))
        it->second.depth.push_back(f);
    }
    for (auto& [folder, c] : by_folder) {
      c.folder = folder;
      c.name = folder.empty() ? root_name : folder;
      std::sort(c.rgb.begin(), c.rgb.end(), natural_less);
      std::sort(c.depth.begin(), c.depth.end(), natural_less);
      out.push_back(std::move(c));
    }
  } else if (o.layout == "video") {
    for (const auto& f : files) {
      if (!glob_match(rgb_glob, f, /*slashes=*/true)) continue;
      Candidate c;
      c.video = f;
      c.folder = fs::path(f).parent_path().generic_string();
      std::string stem = fs::path(f).stem().string();
      if (stem.size() > 4 && stem.compare(stem.size() - 4, 4, "_rgb") == 0) stem.resize(stem.size() - 4);
      c.name = joined(c.folder, stem);
      std::string pattern = replace_all(replace_all(depth_glob, "{stem}", stem), "{dir}", c.folder);
      while (pattern.rfind("/", 0) == 0) pattern.erase(0, 1);  // {dir} empty at the root
      for (const auto& d : files)
        if (glob_match(pattern, d)) c.depth.push_back(d);
      std::sort(c.depth.begin(), c.depth.end(), natural_less);
      if (c.depth.empty()) {
        skipped.push_back({f, "no depth frames match '" + pattern + "' (--depth '" + depth_glob +
                                  "'; {dir} is the video's folder, {stem} its name without extension and _rgb)"});
        continue;
      }
      out.push_back(std::move(c));
    }
  } else if (o.layout == "tum") {
    for (const auto& f : files) {
      if (fs::path(f).filename() != "rgb.txt") continue;
      Candidate c;
      c.folder = fs::path(f).parent_path().generic_string();
      c.name = c.folder.empty() ? root_name : c.folder;
      if (!fs::exists(root / joined(c.folder, "depth.txt"))) {
        skipped.push_back({f, "no depth.txt beside it (a TUM RGB-D sequence has rgb.txt and depth.txt)"});
        continue;
      }
      try {
        read_tum_list(root, c.folder, "rgb.txt", c.rgb, c.rgb_times);
        read_tum_list(root, c.folder, "depth.txt", c.depth, c.depth_times);
      } catch (const DataError& e) {
        skipped.push_back({f, e.what()});
        continue;
      }
      out.push_back(std::move(c));
    }
  } else {
    fail("--layout '" + o.layout + "': expected frames, video or tum");
  }
  return out;
}

// Checks one candidate's files and builds its sequence; the reason when it cannot be used.
std::string build_sequence(const IndexOptions& o, const fs::path& root, const Registration& reg, Candidate& c,
                           Sequence& s) {
  s.name = c.name;
  if (c.depth.empty()) return "no depth frames";
  try {
    if (!c.video.empty()) {
      s.rgb_video = c.video;
      const auto info = video::probe_video((root / c.video).string());
      const long frames =
          info.index_verified ? info.presented : video::VideoReader((root / c.video).string()).count_frames();
      s.rgb_size = {info.width, info.height};
      const auto n = std::min<long>(frames, static_cast<long>(c.depth.size()));
      s.depth_frames.assign(c.depth.begin(), c.depth.begin() + n);
      if (frames != static_cast<long>(c.depth.size()))
        s.notes.push_back(std::to_string(frames) + " video frames and " + std::to_string(c.depth.size()) +
                          " depth frames: the first " + std::to_string(n) + " paired by order");
      s.frames = n;
    } else {
      if (c.rgb.empty()) return "no RGB frames";
      if (!c.rgb_times.empty()) {
        pair_by_time(c, s, o.max_time_difference);
      } else {
        pair_by_number(c, s);
      }
      s.frames = static_cast<long>(s.rgb_frames.size());
      if (s.frames == 0) return "no RGB frame has a depth frame (" + s.notes.back() + ")";
      const auto header = check_image_header(root / s.rgb_frames[0], Where((root / s.rgb_frames[0]).string()));
      if (!header.known) return s.rgb_frames[0] + ": not a PNG, JPEG or BMP image";
      s.rgb_size = {static_cast<int>(header.width), static_cast<int>(header.height)};
    }
    if (s.frames == 0) return "no frame has both RGB and depth";
    const auto first_depth = root / s.depth_frames[0];
    const cv::Mat depth = depth::read_depth_frame(first_depth, s.name, 0, {});
    s.depth_size = depth.size();
    if (reg.kind == "registered") {
      const double a = static_cast<double>(s.rgb_size.width) / s.rgb_size.height;
      const double b = static_cast<double>(s.depth_size.width) / s.depth_size.height;
      if (std::abs(a - b) > 0.01 * a)
        return "depth is " + std::to_string(s.depth_size.width) + "x" + std::to_string(s.depth_size.height) +
               " and RGB " + std::to_string(s.rgb_size.width) + "x" + std::to_string(s.rgb_size.height) +
               ": not the same aspect, so not registered to it (give --registration or --intrinsics)";
      if (s.depth_size != s.rgb_size) {
        std::ostringstream note;
        note << "depth " << s.depth_size.width << "x" << s.depth_size.height << " is resized x" << std::setprecision(3)
             << static_cast<double>(s.rgb_size.width) / s.depth_size.width << " (nearest neighbour) onto the RGB's "
             << s.rgb_size.width << "x" << s.rgb_size.height << " grid";
        s.notes.push_back(note.str());
      }
    }
  } catch (const DataError& e) {
    return e.what();
  }
  return {};
}
}  // namespace

SequenceCatalog index_sequences(const IndexOptions& o) {
  if (o.layout != "frames" && o.layout != "video" && o.layout != "tum")
    fail("--layout '" + o.layout + "': expected frames, video or tum");
  if (o.depth_scale_mm < 0 || !std::isfinite(o.depth_scale_mm))
    fail("--depth-scale must be a positive number of millimetres per depth unit");
  if (!(o.max_time_difference > 0)) fail("--max-time-difference must be positive (seconds)");
  if (!fs::is_directory(o.root)) fail(Where(o.root.string()), "not a folder");
  SequenceCatalog catalog;
  const fs::path root = fs::canonical(o.root);
  catalog.root = root.string();
  catalog.layout = o.layout;
  catalog.depth_scale_mm = o.depth_scale_mm > 0 ? o.depth_scale_mm : (o.layout == "tum" ? 0.2 : 1.0);
  catalog.registration = registration_of(o);
  auto candidates = discover(o, root, catalog.skipped);
  std::vector<Sequence> built(candidates.size());
  std::vector<std::string> why(candidates.size());
  ProgressReport progress(o.progress, "sequences index", candidates.size(), "sequences");
  tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, candidates.size(), [&](std::size_t i) {
      why[i] = build_sequence(o, root, catalog.registration, candidates[i], built[i]);
      progress.advance();
    });
  });
  progress.finish();
  std::set<std::string> names;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const auto where =
        candidates[i].video.empty() ? (candidates[i].folder.empty() ? "." : candidates[i].folder) : candidates[i].video;
    if (!why[i].empty()) {
      catalog.skipped.push_back({where, why[i]});
    } else if (!names.insert(sample_key(built[i].name)).second) {
      catalog.skipped.push_back({where, "a second sequence named (or keyed) '" + sample_key(built[i].name) + "'"});
    } else {
      catalog.sequences.push_back(std::move(built[i]));
    }
  }
  std::sort(catalog.sequences.begin(), catalog.sequences.end(),
            [](const Sequence& a, const Sequence& b) { return a.name < b.name; });
  return catalog;
}

}  // namespace timclr::sequences
