#pragma once
// A generated MA fixture imported into the unified record, shared by the annotation suites.
#include "libdata/annotations/dataset.hpp"
#include "support/test_support.hpp"

namespace timclr::test {

// Writes an MA tree of `images` frames under dir/"ma" and imports it.
annotations::Dataset imported_ma(const ScratchDir& dir, int images);

}  // namespace timclr::test
