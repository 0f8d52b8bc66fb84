#include "support/annotation_fixture.hpp"

#include "libdata/annotations/formats/importer.hpp"
#include "libdata/synth/detection_synth.hpp"

namespace timclr::test {

annotations::Dataset imported_ma(const ScratchDir& dir, int images) {
  synth::DetectionSynthOptions o;
  o.out = dir / "ma";
  o.images = images;
  synth::synth_ma(o);
  annotations::ImportOptions io;
  io.root = dir / "ma";
  return annotations::import_ma(io).dataset;
}

shards::DetectionShardSummary write_shards(const annotations::Dataset& d, const std::filesystem::path& out, int size,
                                           int images_per_shard) {
  shards::DetectionShardOptions o;
  o.size = size;
  o.images_per_shard = images_per_shard;
  return shards::write_detection_shards(d, out, o);
}

}  // namespace timclr::test
