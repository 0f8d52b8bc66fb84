#pragma once
// The sample-selection options shared by `ntu index`, `ntu register` and `pairs build`.
#include "libdata/ntu/filter.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

// --setups --cameras --performers --replications --actions --split --part --benchmark
void add_filter_options(po::options_description& options);
// DataError on malformed lists or an invalid combination.
ntu::SampleFilter filter_from(const po::variables_map& vm);

}  // namespace timclr::cli
