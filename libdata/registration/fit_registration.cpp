// Fitting one depth->colour map per setup+camera from the catalog's skeleton files.
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <mutex>

#include "libdata/core/error.hpp"
#include "libdata/core/progress_sink.hpp"
#include "libdata/core/random.hpp"
#include "libdata/ntu/skeleton.hpp"
#include "libdata/registration/depth_to_color.hpp"

namespace timclr::registration {

namespace {

struct JointPairs {
  std::vector<cv::Point2f> depth, color;
};

bool usable_joint(const ntu::Joint& j) {
  const float v[] = {j.depth_x, j.depth_y, j.color_x, j.color_y};
  for (float x : v)
    if (!std::isfinite(x)) return false;
  return j.tracking_state == 2 && j.depth_x > 0 && j.depth_x < 512 && j.depth_y > 0 && j.depth_y < 424 &&
         j.color_x > 0 && j.color_x < kFullHd.width && j.color_y > 0 && j.color_y < kFullHd.height;
}

void collect(const ntu::SkeletonSequence& seq, JointPairs& out) {
  for (const auto& frame : seq.frames)
    for (const auto& body : frame.bodies) {
      if (body.is_empty()) continue;
      for (const auto& j : body.joints)
        if (usable_joint(j)) {
          out.depth.emplace_back(j.depth_x, j.depth_y);
          out.color.emplace_back(j.color_x, j.color_y);
        }
    }
}

// Keeps at most `limit` pairs, chosen by a hash of their position so the result is deterministic.
void subsample(JointPairs& p, std::size_t limit, const std::string& key) {
  if (p.depth.size() <= limit) return;
  std::vector<std::pair<std::uint64_t, std::size_t>> order(p.depth.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = {hash_keys(hash_string(key), i), i};
  std::sort(order.begin(), order.end());
  JointPairs kept;
  for (std::size_t i = 0; i < limit; ++i) {
    kept.depth.push_back(p.depth[order[i].second]);
    kept.color.push_back(p.color[order[i].second]);
  }
  p = std::move(kept);
}

}  // namespace

RegistrationTable fit_registration(const ntu::Catalog& catalog, const FitOptions& options) {
  std::map<std::string, JointPairs> by_key;
  std::mutex mutex;
  ProgressReport progress(options.progress, "registration: reading skeletons", catalog.samples.size(), "samples");
  tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, catalog.samples.size(), [&](std::size_t i) {
      const auto& entry = catalog.samples[i];
      JointPairs pairs;
      if (!entry.skeleton.empty()) {
        try {
          collect(ntu::read_skeleton(catalog.resolve(entry.skeleton)), pairs);
        } catch (const DataError&) {
          // Already a catalog defect (unreadable-skeleton); the fit uses the other samples.
        }
      }
      {
        std::lock_guard<std::mutex> lock(mutex);
        JointPairs& all = by_key[entry.id.setup_camera()];
        all.depth.insert(all.depth.end(), pairs.depth.begin(), pairs.depth.end());
        all.color.insert(all.color.end(), pairs.color.begin(), pairs.color.end());
      }
      progress.advance();
    });
  });
  progress.finish();
  RegistrationTable table;
  for (auto& [key, pairs] : by_key) {
    // Samples were appended in completion order: sort to make the fit independent of threads.
    std::vector<std::size_t> idx(pairs.depth.size());
    for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
    const JointPairs& group = pairs;  // C++17 lambdas cannot capture a structured binding
    std::sort(idx.begin(), idx.end(), [&group](std::size_t a, std::size_t b) {
      const auto &da = group.depth[a], &db = group.depth[b], &ca = group.color[a], &cb = group.color[b];
      return std::tie(da.x, da.y, ca.x, ca.y) < std::tie(db.x, db.y, cb.x, cb.y);
    });
    JointPairs sorted;
    for (std::size_t i : idx) {
      sorted.depth.push_back(pairs.depth[i]);
      sorted.color.push_back(pairs.color[i]);
    }
    subsample(sorted, options.max_joints_per_key, key);
    if (sorted.depth.size() < 3) continue;  // no usable skeleton: this key falls back to the default map
    table.maps[key] = fit_depth_to_color(sorted.depth, sorted.color, options.ransac_threshold);
  }
  return table;
}

}  // namespace timclr::registration
