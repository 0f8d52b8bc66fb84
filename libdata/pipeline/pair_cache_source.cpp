#include "libdata/pipeline/pair_cache_source.hpp"

#include <cmath>
#include <filesystem>
#include <utility>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/ntu/indexer.hpp"
#include "libdata/pipeline/ntu_frame_loader.hpp"
#include "libdata/pipeline/sequence_frame_loader.hpp"
#include "libdata/registration/depth_to_color.hpp"
#include "libdata/sequences/sequence_catalog.hpp"

namespace timclr::pipeline {
namespace {

ntu::Catalog ntu_catalog(const NtuSourceOptions& o) {
  if (!o.catalog.empty()) {
    ntu::Catalog c = ntu::Catalog::from_json(read_json(o.catalog));
    if (!o.root.empty()) c.root = std::filesystem::absolute(o.root).string();
    return c;
  }
  if (o.root.empty()) fail("give --root (and optionally --catalog)");
  ntu::IndexOptions index;
  index.root = o.root;
  index.filter = o.filter;
  index.threads = o.threads;
  index.progress = o.progress;
  return ntu::index_catalog(index);
}

}  // namespace

PairCacheSource ntu_source(const NtuSourceOptions& o, int height) {
  PairCacheSource s;
  auto catalog = std::make_shared<const ntu::Catalog>(ntu_catalog(o));
  s.origin = o.catalog.empty() ? o.root : o.catalog;
  for (const auto& e : catalog->samples)
    if (o.filter.accepts(e.id)) s.entries.push_back(e);
  const bool defaults = o.registration.empty();
  auto table = std::make_shared<const registration::RegistrationTable>(
      defaults ? registration::RegistrationTable::defaults() : registration::RegistrationTable::load(o.registration));
  if (defaults) {
    s.notes.push_back("registration: built-in defaults (no --registration given)");
    s.messages.push_back(
        "registration: the nominal Kinect v2 map for every setup and camera (no --registration; "
        "`timclr ntu register` fits one per setup+camera from the skeletons)");
  }
  s.registration = table->digest();
  s.filter = o.filter.describe();
  s.frame = cache_frame_size(*catalog, s.entries, height);
  // The loader keeps the catalog and the table it reads from alive.
  s.load = [catalog, table, load = ntu_frame_loader(*catalog, *table)](const ntu::CatalogEntry& e,
                                                                       const std::vector<long>& frames,
                                                                       cv::Size size) { return load(e, frames, size); };
  return s;
}

PairCacheSource sequence_source(const std::string& catalog_file, int height) {
  PairCacheSource s;
  auto own = std::make_shared<const sequences::SequenceCatalog>(
      sequences::SequenceCatalog::from_json(read_json(catalog_file), catalog_file));
  s.origin = catalog_file;
  s.entries = sequences::plan_entries(*own);
  s.registration = own->digest();
  s.filter = "sequences: " + own->layout + " layout, " + std::to_string(own->sequences.size()) + " sequences";
  s.notes.push_back("source: " + catalog_file + " (" + own->root + "), registration " + own->registration.kind +
                    " from " + own->registration.from);
  s.frame_rate = sequences::median_frame_rate(*own);
  s.frame = sequence_frame_size(*own, height);
  s.load = [own, load = sequence_frame_loader(*own)](const ntu::CatalogEntry& e, const std::vector<long>& frames,
                                                     cv::Size size) { return load(e, frames, size); };
  return s;
}

long delta_t_frames(const PairCacheSource& source, double seconds) {
  if (!(seconds > 0) || !std::isfinite(seconds)) fail("--delta-t-seconds must be positive");
  if (!(source.frame_rate > 0))
    fail(source.origin + ": --delta-t-seconds needs timestamped sequences (the tum layout); this source (" +
         source.filter + ") has none: give --delta-t in frames");
  return std::max(1L, std::lround(seconds * source.frame_rate));
}

}  // namespace timclr::pipeline
