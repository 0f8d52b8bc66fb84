// Dataset statistics and tag-based selection.
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <unordered_set>

#include "libdata/annotations/operations/operations.hpp"
#include "libdata/core/error.hpp"

namespace timclr::annotations {

Dataset select(const Dataset& d, const std::string& split, const std::string& testset) {
  Dataset out = d;
  out.images.clear();
  out.annotations.clear();
  std::unordered_set<int> kept;
  for (const auto& im : d.images) {
    if (!split.empty() && im.tag_value("split") != split) continue;
    if (!testset.empty() && !im.has_tag("testset:" + testset)) continue;
    kept.insert(im.id);
    out.images.push_back(im);
  }
  if (out.images.empty())
    fail("no image has " + (split.empty() ? "" : "split:" + split + " ") +
         (testset.empty() ? "" : "testset:" + testset) + " (see timclr labels stats)");
  for (const auto& a : d.annotations)
    if (kept.count(a.image_id)) out.annotations.push_back(a);
  return out;
}

std::string describe(const Dataset& d) {
  std::ostringstream out;
  out << d.name << ": " << d.images.size() << " images, " << d.annotations.size() << " boxes, " << d.categories.size()
      << " classes\n\nboxes per class:\n";
  std::map<int, std::size_t> per_class;
  std::set<int> with_boxes;
  // COCO's small / medium / large cut-offs (32², 96²) plus finer bins, on sqrt(area).
  const double edges[] = {16, 32, 64, 96, 128, 256};
  std::vector<std::size_t> bins(std::size(edges) + 1, 0);
  for (const auto& a : d.annotations) {
    ++per_class[a.category_id];
    with_boxes.insert(a.image_id);
    const double side = std::sqrt(a.w * a.h);
    std::size_t b = 0;
    while (b < std::size(edges) && side >= edges[b]) ++b;
    ++bins[b];
  }
  for (const auto& c : d.categories)
    out << "  " << c.name << (c.supercategory == c.name ? "" : " (" + c.supercategory + ")") << ": " << per_class[c.id]
        << "\n";
  out << "images without boxes: " << d.images.size() - with_boxes.size() << "\n\nbox size (sqrt of area, px):\n";
  for (std::size_t b = 0; b < bins.size(); ++b) {
    const std::string lo = b == 0 ? "0" : std::to_string(static_cast<int>(edges[b - 1]));
    const std::string hi = b < std::size(edges) ? std::to_string(static_cast<int>(edges[b])) : "inf";
    out << "  [" << lo << ", " << hi << "): " << bins[b] << "\n";
  }
  out << "\nper split:\n" << format_counts(count_splits(d));
  std::map<std::string, std::size_t> testsets;
  std::set<std::string> groups;
  for (const auto& im : d.images) {
    groups.insert(im.group);
    for (const auto& t : im.tags)
      if (t.compare(0, 8, "testset:") == 0) ++testsets[t.substr(8)];
  }
  out << "\nper test set:\n";
  if (testsets.empty()) out << "  (none)\n";
  for (const auto& [t, n] : testsets) out << "  " << t << ": " << n << " images\n";
  out << "groups (sequences): " << groups.size() << "\n";
  out << describe_factors(d);
  return out.str();
}

}  // namespace timclr::annotations
