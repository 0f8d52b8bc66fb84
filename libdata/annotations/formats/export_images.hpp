#pragma once
// What both exporters share: putting a source file into an export folder (link or copy), and
// publishing a folder built under a temporary name.
#include "libdata/annotations/formats/exporter.hpp"

namespace timclr::annotations::export_detail {

// Links (absolute target) or copies `source` to `target`, creating parent folders. DataError
// naming both paths when the file system refuses.
void place_image(const fs::path& source, const fs::path& target, ExportOptions::Images mode);

// Replaces `target` by the folder `built` (renamed; an old `target` is removed first, links
// and all, without following them).
void publish_folder(const fs::path& built, const fs::path& target);

}  // namespace timclr::annotations::export_detail
