#pragma once
// One TimCLR training pair as it travels between the builder, the shards and the readers, and
// the interface every pair source (a shard cache, an in-memory list in tests) implements.
#include <cstddef>
#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

namespace timclr::shards {

struct PairMeta {
  std::string sample;  // NTU sample id "SsssCcccPpppRrrrAaaa"
  int t1 = 0;          // frame indices (0-based) in the sample's usable range
  int t2 = 0;
  int setup = 0, camera = 0, performer = 0, replication = 0, action = 0;
  std::int64_t plan_pair = -1;  // index of the pair in the whole build's plan; -1 when the source has none
};

struct PairRecord {
  cv::Mat rgb[2];    // CV_8UC3, RGB channel order (not OpenCV's BGR), H x W, frames t1 and t2
  cv::Mat depth[2];  // CV_16UC1, millimetres registered onto the RGB grid, 0 = no reading
  PairMeta meta;
};

// Random access to pairs. Implementations are safe to call from several threads at once.
class PairSource {
 public:
  virtual ~PairSource() = default;
  virtual std::size_t size() const = 0;
  // Pair i in [0, size()); DataError naming the shard and pair on a read failure.
  virtual PairRecord read(std::size_t i) const = 0;
};

}  // namespace timclr::shards
