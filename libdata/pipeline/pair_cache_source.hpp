#pragma once
// Where a pair cache's videos come from: the one seam between a source of RGB-D videos and the
// builder (pair_cache_builder.hpp). A source is made once, from its own description (an NTU RGB+D
// release, or a sequence catalog of any other source), and hands the builder everything it asks
// of a source: the samples to plan over, a loader for their frames, the frame size, and what the
// manifest records of where they came from. `timclr pairs build` is parse -> source -> build.
//
// A new source is a function returning PairCacheSource; nothing in the builder or the tool's
// build step changes.
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "libdata/core/progress_sink.hpp"
#include "libdata/ntu/catalog.hpp"
#include "libdata/ntu/filter.hpp"
#include "libdata/pipeline/pair_cache_builder.hpp"

namespace timclr::pipeline {

struct PairCacheSource {
  // The samples the plan draws from, already filtered. Their ids are what shards store: an NTU
  // id, or a sequence's key (sequences::sample_key: the shard format's sample strings hold 20
  // bytes, so a longer name is cut and hashed; the manifest keeps nothing else of it).
  std::vector<ntu::CatalogEntry> entries;
  // Decodes the frames of one of `entries`; it owns what it reads from (the catalog, the
  // registration), so it stays valid as long as the source, or a copy of it, lives.
  FrameLoader load;
  cv::Size frame;                     // the shard frame size at the requested working height
  std::string registration;           // digest of the registration applied (BuildParameters::registration)
  std::string filter;                 // what was selected, in words (BuildParameters::filter)
  std::vector<std::string> notes;     // for the manifest's notes
  std::vector<std::string> messages;  // lines for the user, printed by the tool before building
  // Median frames per second over timestamped videos (0: the source counts frames only); what a
  // Δt given in seconds converts with (delta_t_frames).
  double frame_rate = 0;
  std::string origin;  // the file or directory it was made from, for messages
};

// NTU RGB+D: a catalog (read from `catalog`, or indexed from `root` now), the filter applied to
// it, and a registration table (`registration`, or the built-in nominal map when empty, said in
// `messages`). With both `catalog` and `root`, the catalog's root is replaced by `root`.
struct NtuSourceOptions {
  std::string root;
  std::string catalog;
  std::string registration;
  ntu::SampleFilter filter;
  int threads = 0;                   // indexing threads (0 = all cores)
  ProgressSink* progress = nullptr;  // indexing progress
};
PairCacheSource ntu_source(const NtuSourceOptions& options, int height);

// A sequence catalog (`timclr sequences index`): its sequences, its registration and depth scale.
PairCacheSource sequence_source(const std::string& catalog_file, int height);

// `seconds` as frames at the source's frame rate (at least 1). DataError naming the source when it
// has no timestamps (frame_rate 0) or when `seconds` is not positive and finite.
long delta_t_frames(const PairCacheSource& source, double seconds);

}  // namespace timclr::pipeline
