#pragma once
// Joins the caches of `pairs build --worker I --workers N` into one cache holding the whole plan.
#include <filesystem>
#include <vector>

#include "libdata/shards/manifest.hpp"

namespace timclr::pipeline {

// Checks that every input is complete, that all were built with the same parameters (worker
// aside) and the same plan, and that their plan slices are disjoint and cover the whole plan;
// DataError naming the input otherwise. Shards are hard-linked into `out` (copied when linking
// fails, e.g. across file systems) and one manifest lists them in plan order. The merged
// manifest's worker is -1 (a merged cache cannot be resumed as a worker). `out` must not exist
// or be empty.
shards::Manifest merge_pair_caches(const std::vector<std::filesystem::path>& inputs, const std::filesystem::path& out);

}  // namespace timclr::pipeline
