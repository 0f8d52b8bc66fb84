#pragma once
// "Did you mean ...?" for mistyped commands and flags, as git does: the nearest candidates by
// edit distance (Damerau: insert, delete, substitute, swap two neighbours), when near enough.
#include <string>
#include <vector>

namespace timclr {

// Edit distance with adjacent transpositions ("fromat" → "format" is 1).
std::size_t edit_distance(const std::string& a, const std::string& b);

// The candidates nearest to `typed`, best first (ties in the given order). A candidate counts
// only when its distance is at most max(2, min(len) / 3) or when `typed` is a prefix of it;
// empty when nothing is near.
std::vector<std::string> nearest(const std::string& typed, const std::vector<std::string>& candidates);

// " (did you mean 'a'?)" / " (did you mean 'a' or 'b'?)", quoting with `prefix` (e.g. "--"),
// or "" when `matches` is empty. At most three names are listed.
std::string did_you_mean(const std::vector<std::string>& matches, const std::string& prefix = "");

}  // namespace timclr
