#pragma once
// One annotation importer on a dataset root made of the input's files: the importer as
// `labels import --format F --no-check-images` runs it (images are not there; their sizes come
// from the annotation files), then the dataset's own checks. A file the importer skips is a
// normal outcome, as is a DataError for the whole import.
#include <string>
#include <utility>
#include <vector>

#include "libdata/annotations/dataset.hpp"
#include "libdata/annotations/formats/importer.hpp"
#include "tests/fuzz/fuzz_support.hpp"

namespace timclr::fuzz {

// `files`: the relative paths the input's parts are written to, in order.
inline void import_files(const char* format, const std::vector<std::string>& files, const std::uint8_t* data,
                         std::size_t size) {
  const auto root = fresh_scratch();
  const auto contents = parts(text(data, size), files.size());
  for (std::size_t k = 0; k < files.size(); ++k) put(files[k], contents[k]);
  annotations::ImportOptions o;
  o.root = root;
  o.check_images = false;
  refuses_or_reads([&] {
    const auto r = annotations::find_importer(format).run(o);
    if (!r.dataset.images.empty()) annotations::validate(r.dataset);
    (void)r.report.summary();
  });
}

}  // namespace timclr::fuzz
