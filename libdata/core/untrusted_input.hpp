#pragma once
// Helpers for what comes from files timclr does not control: paths that must stay inside a
// dataset root, and content quoted in error messages.
#include <cstddef>
#include <filesystem>
#include <string>

namespace timclr {

// True when `path`, with every symbolic link resolved (weakly_canonical), lies inside `root`
// (also resolved). A link that leads out of the root is outside, whatever its name says.
bool resolves_inside(const std::filesystem::path& root, const std::filesystem::path& path);

// At most `max` characters of a file's content, for quoting in a message: anything but printable
// ASCII becomes '?', and a longer text ends in "...". Messages never echo more than this.
std::string excerpt(const std::string& text, std::size_t max = 24);

}  // namespace timclr
