// timclr pairs dump: one pair of a cache as raw arrays + JSON, as the C++ reader sees it (used to
// check that other readers, e.g. h5py, agree).
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "libdata/core/files.hpp"
#include "libdata/shards/shard_reader.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {
namespace {

void write_frames(const std::filesystem::path& path, const cv::Mat (&frames)[2]) {
  std::ofstream out(path, std::ios::binary);
  for (const auto& f : frames) {
    const cv::Mat dense = f.isContinuous() ? f : f.clone();
    out.write(reinterpret_cast<const char*>(dense.data),
              static_cast<std::streamsize>(dense.total() * dense.elemSize()));
  }
}

}  // namespace

int pairs_dump(int argc, char** argv) {
  po::options_description options("options");
  std::string cache, out;
  std::size_t index = 0;
  options.add_options()("cache", po::value(&cache)->required(), "pair cache directory (positional)")(
      "pair", po::value(&index)->default_value(0), "pair index in the cache")(
      "out", po::value(&out)->required(),
      "directory for pair.json, rgb.u8 [2,H,W,3], depth.u16 [2,H,W] (native order)");
  po::positional_options_description positional;
  positional.add("cache", 1);
  auto parsed = parse(argc, argv, "timclr pairs dump CACHE --pair I --out DIR", options, positional);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    shards::ShardReader reader(cache);
    const auto pair = reader.read(index);
    std::filesystem::create_directories(out);
    write_frames(std::filesystem::path(out) / "rgb.u8", pair.rgb);
    write_frames(std::filesystem::path(out) / "depth.u16", pair.depth);
    const auto& m = pair.meta;
    write_json_atomic(std::filesystem::path(out) / "pair.json", {{"pair", index},
                                                                 {"sample", m.sample},
                                                                 {"t1", m.t1},
                                                                 {"t2", m.t2},
                                                                 {"plan_pair", m.plan_pair},
                                                                 {"setup", m.setup},
                                                                 {"camera", m.camera},
                                                                 {"performer", m.performer},
                                                                 {"replication", m.replication},
                                                                 {"action", m.action},
                                                                 {"height", pair.rgb[0].rows},
                                                                 {"width", pair.rgb[0].cols}});
    std::cout << "pair " << index << " (" << m.sample << " t1 " << m.t1 << " t2 " << m.t2 << ") written to " << out
              << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
