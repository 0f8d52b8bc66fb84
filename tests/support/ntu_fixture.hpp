#pragma once
// Synthetic NTU RGB+D trees for tests, generated once per option set and shared (read-only) by
// every test process: they live under the temp dir, keyed by the options.
#include <filesystem>

#include "libdata/synth/ntu_synth.hpp"

namespace timclr::test {

// Small default: 6 samples, 60 frames, 160x90 video, every defect planted except where `clean`.
synth::NtuSynthOptions small_ntu_options(bool clean = false);

// Path of a tree generated with `options` (its `out` is ignored). Do not modify it: copy first.
std::filesystem::path ntu_fixture(synth::NtuSynthOptions options);

}  // namespace timclr::test
