#pragma once
// Dataset-level operations over the unified record: relabel, split, merge, stats. Each is a pure
// function of its inputs (same inputs and seed, same output on any machine).
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "libdata/annotations/dataset.hpp"

namespace timclr::annotations {

// Class map: source name → target name (many-to-one and rename), or nullopt (drop the boxes).
struct ClassMap {
  std::map<std::string, std::optional<std::string>> entries;
  std::map<std::string, std::string> supercategory;  // target → "person" / "body-part" (optional)
  bool keep_unmapped = false;                        // false: a class without an entry is an error
};

// {"map": {"pedestrian": "person", "clutter": null}, "supercategory": {...}, "keep_unmapped": false};
// DataError with the JSON path on a malformed file.
ClassMap read_class_map(const fs::path& path);
// Presets: "ma-person" (the five MA classes and `pedestrian` → person), "usar-body-parts" (the six
// body parts kept). DataError naming the known presets otherwise.
ClassMap class_map_preset(const std::string& name);

// Applies `map`; categories are renumbered from 1 in order of first appearance of each target.
// DataError naming the class (and a box's source file and line) when a class has no entry.
Dataset relabel(const Dataset& dataset, const ClassMap& map);

struct SplitOptions {
  std::vector<std::pair<std::string, double>> ratios;  // e.g. {{"train", 0.65}, {"test", 0.35}}
  bool by_group = true;                                // whole groups (sequences) go to one split
  bool stratify = false;                               // balance boxes per class across splits as well as images
  // Factors to balance too: each category of a box factor (or of an image factor, counted per
  // image) is a stratum, e.g. {"pose", "occlusion", "light"}. Amounts are not stratified.
  std::vector<std::string> stratify_factors;
  std::uint64_t seed = 0;
};

// Counts per split (and "all"): images and boxes per class name.
struct SplitCounts {
  std::map<std::string, std::size_t> images;
  std::map<std::string, std::map<std::string, std::size_t>> boxes;  // split → class → boxes
};

// Tags every image "split:<name>" (replacing earlier split tags). Ratios must be > 0 and sum to 1
// (± 0.001). Deterministic in `seed`; groups never straddle splits when `by_group`.
Dataset split(const Dataset& dataset, const SplitOptions& options);
// "train=0.65,test=0.35" → ratios; DataError on malformed text.
std::vector<std::pair<std::string, double>> parse_ratios(const std::string& text);
SplitCounts count_splits(const Dataset& dataset);
std::string format_counts(const SplitCounts& counts);
// "N images in G groups (largest: K images)", and a warning line when every image falls in one
// group or when groups are so large that a split cannot follow its ratios (a split keeps
// groups whole: an importer's groups, or file-name prefixes, see labels import --help).
std::string group_report(const Dataset& dataset);
// Warnings on a split just made: a requested part left empty, or a part that misses its
// ratio by more than the largest group's size; each suggests --group-by none.
std::vector<std::string> split_warnings(const Dataset& split, const SplitOptions& options);

// Joins datasets: categories unified by name, image and annotation ids renumbered, image paths
// rewritten against the deepest common root. DataError when two images share one RGB path.
Dataset merge(const std::vector<Dataset>& datasets, const std::string& name);

// Images, boxes per class, box size histogram (sqrt of area), per split and per test set.
std::string describe(const Dataset& dataset);

// The factor histogram (empty when no image or box records factors): per factor, each
// category's count, and for amounts min / mean / max plus a histogram in fifths when they are
// fractions in [0, 1]; images and boxes separately.
std::string describe_factors(const Dataset& dataset);

// Images selected by optional "split:<s>" and "testset:<t>" tags (empty = no filter), with only
// their annotations; DataError when nothing matches.
Dataset select(const Dataset& dataset, const std::string& split, const std::string& testset);

// Differences between two datasets' boxes, matching images by RGB path and boxes by class name
// and position (each image's boxes sorted by class, x, y): one line per difference, empty when
// every box agrees within `tolerance_px`. For checking conversions.
std::vector<std::string> box_differences(const Dataset& expected, const Dataset& actual, double tolerance_px);

}  // namespace timclr::annotations
