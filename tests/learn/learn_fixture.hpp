#pragma once
// A small pair cache for the learner tests, built once per machine (keyed by its parameters)
// through the real CLI: synthetic NTU (clean, 12 videos of 80 frames at 320x180), catalog,
// registration, pair build (Δt 20, 4 pairs per video, 64-pixel height). Read-only: copy first.
#include <filesystem>
#include <string>

namespace timclr::test {

std::filesystem::path learn_pair_cache();

// /usr/bin/python3 with torch and torchvision, or "" when they are missing.
std::string torch_python();

// Path of tests/learn/reference.py in the source tree.
std::string reference_script();

}  // namespace timclr::test
