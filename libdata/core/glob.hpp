#pragma once
// File-name globs and orders for folders of frames: `*`, `?`, `[...]` (fnmatch) plus `{a,b}`
// alternatives, numeric-aware ordering, and a folder's files.
#include <filesystem>
#include <string>
#include <vector>

namespace timclr {

// `pattern` (with {a,b} alternatives, nested too) matches `text`; `*` does not cross '/' unless
// `slashes`. An unbalanced '{' is a literal.
bool glob_match(const std::string& pattern, const std::string& text, bool slashes = false);

// Compares file names by their digit runs as numbers: frame_9 before frame_10 (frame_010 and
// frame_10 are equivalent).
bool natural_less(const std::string& a, const std::string& b);

// The regular files under `root` (recursively), relative to it with '/' separators, sorted;
// names starting with '.' are left out (and hidden folders not entered). DataError naming the
// folder when it cannot be listed.
std::vector<std::string> files_under(const std::filesystem::path& root);

}  // namespace timclr
