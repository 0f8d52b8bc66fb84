#pragma once
// Pieces shared by the importers: folders, image checks, box placement, list files.
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "libdata/annotations/formats/importer.hpp"
#include "libdata/core/error.hpp"

namespace timclr::annotations::import_detail {

// An empty result of the importer `format` for `o.root` (the dataset's name and root set).
ImportResult empty_result(const std::string& format, const ImportOptions& o);
// `override_dir` if given (absolute, or relative to the root), else `fallback` under the root.
fs::path folder(const ImportOptions& o, const std::string& override_dir, const std::string& fallback);
// `path` relative to the root (for messages and the record), generic form.
std::string relative_to_root(const ImportOptions& o, const fs::path& path);
// Regular files in `dir` ending in `extension`, sorted by name; DataError when `dir` is missing.
std::vector<fs::path> files_in(const fs::path& dir, const std::string& extension);

// Group of a frame from its stem: the part before a trailing "_<digits>" ("seq3_000012" →
// "seq3"); the stem itself otherwise, so frames without a sequence are their own group.
std::string group_of_stem(const std::string& stem);

// Reads every <dir>/*.txt list (one frame per line, as stem, file name or path) into
// stem → tags, through `tag_for(list name)` (empty tag = list ignored). Missing dir = no lists.
std::map<std::string, std::vector<std::string>> read_lists(
    const fs::path& dir, const std::function<std::string(const std::string&)>& tag_for);
// The default rule: "TS1".."TSn" and "TestSet<n>[_...]" → "testset:TSn"; others "imageset:<name>".
std::string testset_tag(const std::string& list_name);

// Joins `name` (a file name from an annotation) to a folder, relative to the root; DataError
// when it is absolute or escapes the root.
std::string image_path(const ImportOptions& o, const fs::path& dir, const std::string& name, const Where& where);

// Checks the RGB image exists (when checking images) and returns its size, or {0, 0} unknown.
struct Size {
  int width = 0, height = 0;
};
Size check_rgb(const ImportOptions& o, const std::string& rgb, const Where& where);
// Checks a depth image exists and is 16-bit single-channel.
void check_depth(const ImportOptions& o, const std::string& depth, const Where& where);
// DataError at `where` when an annotation file states a size no image can have (beyond
// kMaxImageSide / kMaxImagePixels): with --no-check-images nothing else contradicts it, and
// later steps would size buffers by it.
void check_stated_size(int width, int height, const Where& where);

// Validates a box (positive size: DataError), clips it to the image with a warning, or rejects
// it under --strict. Returns the annotation ready to add.
void place_box(Annotation& a, const Image& image, const ImportOptions& o, const Where& where, ImportReport& report);

// Runs `body` for each file, turning DataErrors into skipped entries and counting files.
void for_each_file(const std::vector<fs::path>& files, const ImportOptions& o, ImportReport& report,
                   const std::function<void(const fs::path&, const std::string& shown)>& body);

// Counts images and boxes into the report and validates the result.
void finish(ImportResult& result);

}  // namespace timclr::annotations::import_detail
