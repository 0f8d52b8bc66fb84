// verify_cache (declared in shard_reader.hpp): every check a reader or a resumed build relies on.
#include <filesystem>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/shards/shard_file.hpp"
#include "libdata/shards/shard_reader.hpp"
#include "libdata/shards/shard_writer.hpp"

namespace timclr::shards {
namespace {

// Attributes of a shard that must equal the build parameters.
void check_attributes(const PairShardFile& f, const Manifest& m, const ShardEntry& entry,
                      std::vector<std::string>& problems) {
  const auto& p = m.parameters;
  const auto& file = f.file();
  auto expect = [&](const char* name, bool same) {
    if (!same) problems.push_back(f.path() + ": attribute " + name + " differs from the manifest");
  };
  expect("delta_t", h5::int_attribute(file, "delta_t") == p.plan.delta_t);
  expect("seed", h5::int_attribute(file, "seed") == static_cast<std::int64_t>(p.plan.seed));
  expect("mode", h5::string_attribute(file, "mode") == pairs::to_string(p.plan.mode));
  expect("registration", h5::string_attribute(file, "registration") == p.registration);
  expect("first_plan_pair", h5::int_attribute(file, "first_plan_pair") == entry.first_plan_pair);
  expect("views", h5::int_attribute(file, "views") == p.views);
  if (p.views > 0) {
    const auto s = static_cast<hsize_t>(h5::int_attribute(file, "view_size"));
    const auto n = static_cast<hsize_t>(entry.pairs), v = static_cast<hsize_t>(p.views);
    expect("view_rgb shape", h5::exists(file, "view_rgb") && h5::dims(h5::open_dataset(file, "view_rgb")) ==
                                                                 std::vector<hsize_t>{n, v, 2, s, s, 3});
    expect("view_depth shape", h5::exists(file, "view_depth") && h5::dims(h5::open_dataset(file, "view_depth")) ==
                                                                     std::vector<hsize_t>{n, v, 2, s, s});
  }
  expect("height", f.height() == p.height);
  expect("width", f.width() == p.width);
}

void check_pairs(const PairShardFile& f, const Manifest& m, const ShardEntry& entry,
                 std::vector<std::string>& problems) {
  if (static_cast<std::int64_t>(f.size()) != entry.pairs) {
    problems.push_back(f.path() + ": holds " + std::to_string(f.size()) + " pairs, the manifest says " +
                       std::to_string(entry.pairs));
    return;
  }
  const long dt = m.parameters.plan.mode == pairs::PairMode::kAugmentOnly ? 0 : m.parameters.plan.delta_t;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const PairMeta& meta = f.meta(i);
    if (meta.t2 - meta.t1 != dt || meta.t1 < 0) {
      problems.push_back(f.path() + ": pair " + std::to_string(i) + " (sample " + meta.sample +
                         "): t2 - t1 = " + std::to_string(meta.t2 - meta.t1) + ", expected " + std::to_string(dt));
      return;
    }
    if (meta.sample < entry.first_sample || meta.sample > entry.last_sample) {
      problems.push_back(f.path() + ": pair " + std::to_string(i) + " sample " + meta.sample +
                         " lies outside the manifest's sample range");
      return;
    }
  }
}

// The shards must tile the cache's plan slice, and every planned pair must be either in a shard
// or accounted for by a defect.
void check_coverage(const Manifest& m, const std::string& where, std::vector<std::string>& problems) {
  std::int64_t next = m.plan.begin, lost = 0;
  for (const auto& s : m.shards) {
    if (s.first_plan_pair != next)
      problems.push_back(where + ": shard " + s.file + " does not start where the previous one ends");
    next = s.first_plan_pair + s.plan_pairs;
  }
  if (next != m.plan.end) problems.push_back(where + ": the shards do not cover the plan slice");
  for (const auto& d : m.defects) lost += d.pairs_lost;
  if (m.pairs() + lost != m.plan.end - m.plan.begin)
    problems.push_back(where + ": " + std::to_string(m.pairs()) + " pairs + " + std::to_string(lost) +
                       " lost to defects != " + std::to_string(m.plan.end - m.plan.begin) + " planned");
}

void check_shard(const std::filesystem::path& dir, const Manifest& m, const ShardEntry& entry,
                 std::vector<std::string>& problems) {
  const auto path = dir / entry.file;
  if (!std::filesystem::exists(path)) {
    problems.push_back(path.string() + ": missing");
    return;
  }
  if (file_digest(path) != entry.digest) {
    problems.push_back(path.string() + ": xxh128 digest differs from the manifest (corrupt or replaced)");
    return;
  }
  try {
    PairShardFile f(path, entry.pairs);
    check_attributes(f, m, entry, problems);
    check_pairs(f, m, entry, problems);
  } catch (const DataError& e) {
    problems.push_back(e.what());
  }
}

}  // namespace

std::vector<std::string> verify_shard(const std::filesystem::path& cache_dir, const Manifest& manifest,
                                      const ShardEntry& entry) {
  std::vector<std::string> problems;
  check_shard(cache_dir, manifest, entry, problems);
  return problems;
}

VerifyReport verify_cache(const std::filesystem::path& cache_dir) {
  VerifyReport report;
  Manifest m;
  const std::string where = (cache_dir / kManifestName).string();
  try {
    m = Manifest::load(cache_dir);
  } catch (const DataError& e) {
    report.problems.push_back(e.what());
    return report;
  }
  if (!m.complete) report.problems.push_back(where + ": the build is not complete");
  check_coverage(m, where, report.problems);
  for (const auto& entry : m.shards) check_shard(cache_dir, m, entry, report.problems);
  report.shards = static_cast<std::int64_t>(m.shards.size());
  report.pairs = m.pairs();
  return report;
}

}  // namespace timclr::shards
