#pragma once
// `timclr pretrain eval`: a label-free check of a pretraining run, pair retrieval
// (eval/retrieval.hpp) on pairs of videos the run did not train on (its holdout.json; with
// another cache, every video the run did not train on), for the trained encoder and for the
// same network at its random initialisation (seeded as the run was), beside two matchers that
// learned nothing (an 8x8 thumbnail and a colour / depth histogram: eval/retrieval.hpp), which
// give the numbers their scale.
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "liblearn/eval/retrieval.hpp"

namespace timclr::learn {

struct PretrainEvalRequest {
  std::filesystem::path run;  // a pretraining run directory
  std::string shards;         // the cache to take pairs from; empty = the run's
  std::size_t max_pairs = 512;
  bool trained_videos = false;  // score pairs of the videos the run trained on (memorisation check)
  int size = 0;                 // view side; 0 = the run's --size
  std::string device;           // cpu | cuda; empty = the run's (DataError where it is not there)
  std::string out;              // write the scores as JSON
  int threads = 0;              // libtorch threads, 0 = one per core (core/runtime.hpp)
};

struct PretrainEvalReport {
  std::size_t pairs = 0, videos = 0;
  bool trained_videos = false;
  // One per representation, in the same order (rgbd, rgb, depth).
  std::vector<RetrievalScore> trained, random, thumbnail, histogram;
  nlohmann::json json;  // what --out writes
};

// DataError for a directory that is not a pretraining run, a cache that does not open, fewer
// than 2 pairs to score, or a device this machine does not have.
PretrainEvalReport run_pretrain_eval(const PretrainEvalRequest& request);

}  // namespace timclr::learn
