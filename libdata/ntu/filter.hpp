#pragma once
// Sample selection: id ranges ("A001-A060,A102" or "1-60,102") and the standard NTU RGB+D
// evaluation splits (cross-subject, cross-view, cross-setup) under the NTU60 or NTU120 rules.
#include <string>
#include <string_view>
#include <vector>

#include "libdata/ntu/sample_id.hpp"

namespace timclr::ntu {

// A set of ids given as comma-separated values and inclusive ranges. Empty = everything.
struct IdSet {
  struct Range {
    int lo, hi;
  };
  std::vector<Range> ranges;

  bool empty() const { return ranges.empty(); }
  bool contains(int value) const;
  // Parses "A001-A060,A102", "1-60,102" or "A1-A5"; `letter` is the optional prefix ('A', 'S', ...).
  // DataError naming the option text on malformed input or lo > hi.
  static IdSet parse(std::string_view text, char letter);
};

enum class Split { kNone, kCrossSubject, kCrossView, kCrossSetup };
enum class Part { kTrain, kTest };
enum class Benchmark { kNtu60, kNtu120 };

// "cross-subject" | "cross-view" | "cross-setup" | "none"; DataError otherwise.
Split parse_split(std::string_view text);
Part parse_part(std::string_view text);            // "train" | "test"
Benchmark parse_benchmark(std::string_view text);  // "ntu60" | "ntu120"

// The training performers of the cross-subject split (NTU60: 20 ids; NTU120: 53 ids).
const std::vector<int>& cross_subject_training_performers(Benchmark benchmark);

// True when `id` is in the training part of `split` under `benchmark`'s rules:
// cross-subject by performer list, cross-view cameras 2 and 3, cross-setup even setup ids.
bool in_training_part(const SampleId& id, Split split, Benchmark benchmark);

// True for samples of the NTU60 release (setups S001-S017, actions A001-A060).
bool in_ntu60(const SampleId& id);

struct SampleFilter {
  IdSet setups, cameras, performers, replications, actions;
  Split split = Split::kNone;
  Part part = Part::kTrain;
  // NTU60 rules also restrict to NTU60's samples; cross-setup exists only under NTU120.
  Benchmark benchmark = Benchmark::kNtu120;

  bool accepts(const SampleId& id) const;
  // Checks the combination (e.g. cross-setup with NTU60 is an error). DataError when invalid.
  void validate() const;
  // A one-line human description ("setups 1-3, cross-subject train (ntu120)").
  std::string describe() const;
};

}  // namespace timclr::ntu
