// verify_detection_shards (declared in detection_shard_writer.hpp): what `shards verify` checks on a
// detection-shard folder.
#include <nlohmann/json.hpp>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/json_fields.hpp"
#include "libdata/shards/detection_shard_writer.hpp"
#include "libdata/shards/h5.hpp"

namespace timclr::shards {
namespace {

void check_shard(const fs::path& path, const nlohmann::json& entry, std::int64_t size, DetectionVerifyReport& r) {
  if (!fs::exists(path)) return r.problems.push_back(path.string() + ": missing");
  if (file_digest(path) != entry.at("digest").get<std::string>())
    return r.problems.push_back(path.string() + ": xxh128 digest differs from the manifest (corrupt or replaced)");
  const auto images = entry.at("images").get<std::int64_t>(), boxes = entry.at("boxes").get<std::int64_t>();
  const h5::Handle f = h5::open_file(path);
  const auto s = static_cast<hsize_t>(size), n = static_cast<hsize_t>(images);
  if (h5::int_attribute(f, "size") != size) r.problems.push_back(path.string() + ": size differs from the manifest");
  if (h5::dims(h5::open_dataset(f, "rgb")) != std::vector<hsize_t>{n, s, s, 3} ||
      h5::dims(h5::open_dataset(f, "depth")) != std::vector<hsize_t>{n, s, s})
    r.problems.push_back(path.string() + ": image datasets do not hold the manifest's " + std::to_string(images) +
                         " images of " + std::to_string(size) + " px");
  if (h5::dims(h5::open_dataset(f, "box_category")) != std::vector<hsize_t>{static_cast<hsize_t>(boxes)})
    r.problems.push_back(path.string() + ": box table does not hold the manifest's " + std::to_string(boxes) +
                         " boxes");
  r.images += images;
  r.boxes += boxes;
}

}  // namespace

bool is_detection_shard_folder(const fs::path& dir) {
  const fs::path manifest = dir / "manifest.json";
  if (!fs::exists(manifest)) return false;
  try {
    const auto j = read_json(manifest);
    return tag_is(j, "kind", "detection-shards");
  } catch (const DataError&) {
    return false;
  }
}

DetectionVerifyReport verify_detection_shards(const fs::path& dir) {
  DetectionVerifyReport r;
  const std::string where = (dir / "manifest.json").string();
  try {
    const auto m = read_json(dir / "manifest.json");
    if (!tag_is(m, "kind", "detection-shards")) fail({where}, "not a detection-shard manifest");
    const auto size = m.at("size").get<std::int64_t>();
    for (const auto& entry : m.at("shards")) {
      ++r.shards;
      try {
        check_shard(dir / entry.at("file").get<std::string>(), entry, size, r);
      } catch (const DataError& e) {
        r.problems.push_back(e.what());
      }
    }
    if (r.images != m.at("images").get<std::int64_t>() || r.boxes != m.at("boxes").get<std::int64_t>())
      r.problems.push_back(where + ": the shards' image and box counts do not add up to the totals");
  } catch (const nlohmann::json::exception& e) {
    r.problems.push_back(where + ": malformed manifest: " + e.what());
  } catch (const DataError& e) {
    r.problems.push_back(e.what());
  }
  return r;
}

}  // namespace timclr::shards
