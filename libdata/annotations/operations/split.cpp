// Group-aware, optionally stratified, deterministic splits.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <numeric>
#include <sstream>
#include <unordered_map>

#include "libdata/annotations/operations/operations.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/random.hpp"

namespace timclr::annotations {

std::vector<std::pair<std::string, double>> parse_ratios(const std::string& text) {
  std::vector<std::pair<std::string, double>> out;
  std::istringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    const auto eq = item.find('=');
    char* end = nullptr;
    const double v = eq == std::string::npos ? 0 : std::strtod(item.c_str() + eq + 1, &end);
    if (eq == 0 || eq == std::string::npos || !end || *end != '\0' || !(v > 0))
      fail("--ratios: '" + item + "' is not name=fraction (e.g. train=0.65,test=0.35)");
    out.emplace_back(item.substr(0, eq), v);
  }
  return out;
}

namespace {

struct Unit {
  std::vector<std::size_t> images;  // indices into dataset.images
  std::vector<double> strata;       // boxes (or images) per stratum
};

// The strata a split balances: one per class when stratifying, one per category of each
// requested factor ("pose=sitting"), numbered in order of first appearance.
class Strata {
 public:
  Strata(const Dataset& d, const SplitOptions& o) : o_(o) {
    if (o.stratify)
      for (const auto& c : d.categories) index_["class:" + std::to_string(c.id)] = index_.size();
  }
  // Strata of a box (or, when `a` is null, of an image by its own factors).
  std::vector<std::size_t> of(const Image& im, const Annotation* a) {
    std::vector<std::size_t> out;
    if (a && o_.stratify) out.push_back(index_.at("class:" + std::to_string(a->category_id)));
    for (const auto& key : o_.stratify_factors) {
      const Factors& f = a ? a->factors : im.factors;
      auto it = f.find(key);
      if (it == f.end() || !std::holds_alternative<std::string>(it->second)) continue;
      out.push_back(index_.emplace(key + "=" + std::get<std::string>(it->second), index_.size()).first->second);
    }
    return out;
  }
  std::size_t size() const { return index_.size(); }

 private:
  const SplitOptions& o_;
  std::map<std::string, std::size_t> index_;
};

std::vector<Unit> units_of(const Dataset& d, const SplitOptions& o, std::size_t& strata_count) {
  Strata strata(d, o);
  std::unordered_map<int, std::size_t> image_index;
  std::vector<Unit> units;
  std::vector<std::vector<std::size_t>> hits;        // per unit: stratum of each box / image
  std::map<std::string, std::size_t> unit_of_group;  // ordered: the shuffle below fixes the order
  std::vector<std::size_t> unit_of_image(d.images.size());
  for (std::size_t k = 0; k < d.images.size(); ++k) {
    image_index[d.images[k].id] = k;
    const std::string key = o.by_group && !d.images[k].group.empty() ? d.images[k].group : "\x01" + std::to_string(k);
    auto [it, fresh] = unit_of_group.emplace(key, units.size());
    if (fresh) units.push_back({}), hits.emplace_back();
    units[it->second].images.push_back(k);
    unit_of_image[k] = it->second;
    for (std::size_t s : strata.of(d.images[k], nullptr)) hits[it->second].push_back(s);
  }
  for (const auto& a : d.annotations) {
    const std::size_t k = image_index.at(a.image_id);
    for (std::size_t s : strata.of(d.images[k], &a)) hits[unit_of_image[k]].push_back(s);
  }
  strata_count = strata.size();
  for (std::size_t u = 0; u < units.size(); ++u) {
    units[u].strata.assign(strata_count, 0.0);
    for (std::size_t s : hits[u]) units[u].strata[s] += 1;
  }
  return units;
}

}  // namespace

Dataset split(const Dataset& d, const SplitOptions& o) {
  if (o.ratios.empty()) fail("split: no ratios given");
  const double sum =
      std::accumulate(o.ratios.begin(), o.ratios.end(), 0.0, [](double s, const auto& r) { return s + r.second; });
  if (std::fabs(sum - 1.0) > 1e-3) fail("split: ratios sum to " + std::to_string(sum) + ", not 1");
  std::size_t classes = 0;  // strata: classes and factor categories
  std::vector<Unit> units = units_of(d, o, classes);
  // Fisher-Yates with our own generator: the order must not depend on the standard library.
  SplitMix64 rng(o.seed);
  for (std::size_t k = units.size(); k > 1; --k) std::swap(units[k - 1], units[rng.next() % k]);
  // Big units first, so that the small ones can even out what they leave (stable: ties keep the
  // shuffled order).
  std::stable_sort(units.begin(), units.end(),
                   [](const Unit& a, const Unit& b) { return a.images.size() > b.images.size(); });
  const std::size_t n = o.ratios.size();
  std::vector<double> images(n, 0.0);
  std::vector<std::vector<double>> boxes(n, std::vector<double>(classes, 0.0));
  std::vector<double> class_total(classes, 0.0);
  for (const auto& u : units)
    for (std::size_t c = 0; c < classes; ++c) class_total[c] += u.strata[c];
  const double image_total = static_cast<double>(d.images.size());
  Dataset out = d;
  for (const auto& u : units) {
    // Put the unit where it shrinks the shortfall most: images always, boxes per class too when
    // stratifying (each class weighted by its rarity, so rare classes reach every split).
    std::size_t best = 0;
    double best_score = -1e300;
    for (std::size_t s = 0; s < n; ++s) {
      const double want = o.ratios[s].second;
      double score =
          (want * image_total - images[s]) * static_cast<double>(u.images.size()) / std::max(1.0, image_total);
      for (std::size_t c = 0; c < classes; ++c)
        if (u.strata[c] > 0)
          score += (want * class_total[c] - boxes[s][c]) * u.strata[c] / (class_total[c] * class_total[c]);
      if (score > best_score + 1e-12) best = s, best_score = score;
    }
    images[best] += static_cast<double>(u.images.size());
    for (std::size_t c = 0; c < classes; ++c) boxes[best][c] += u.strata[c];
    for (std::size_t k : u.images) out.images[k].set_tag("split", o.ratios[best].first);
  }
  return out;
}

SplitCounts count_splits(const Dataset& d) {
  SplitCounts c;
  std::unordered_map<int, std::string> split_of;
  for (const auto& im : d.images) {
    std::string s = im.tag_value("split");
    if (s.empty()) s = "(none)";
    split_of[im.id] = s;
    ++c.images[s];
    ++c.images["all"];
  }
  for (const auto& a : d.annotations) {
    const std::string& name = d.category(a.category_id)->name;
    ++c.boxes[split_of[a.image_id]][name];
    ++c.boxes["all"][name];
  }
  return c;
}

std::string format_counts(const SplitCounts& c) {
  std::ostringstream out;
  for (const auto& [split, n] : c.images) {
    out << split << ": " << n << " images";
    auto b = c.boxes.find(split);
    if (b != c.boxes.end())
      for (const auto& [cls, k] : b->second) out << ", " << cls << " " << k;
    out << "\n";
  }
  return out.str();
}

namespace {

std::map<std::string, std::size_t> group_sizes(const Dataset& d) {
  std::map<std::string, std::size_t> sizes;
  for (std::size_t k = 0; k < d.images.size(); ++k)
    ++sizes[d.images[k].group.empty() ? "\x01" + std::to_string(k) : d.images[k].group];
  return sizes;
}

std::size_t largest(const std::map<std::string, std::size_t>& sizes) {
  std::size_t m = 0;
  for (const auto& [_, n] : sizes) m = std::max(m, n);
  return m;
}

}  // namespace

std::string group_report(const Dataset& d) {
  const auto sizes = group_sizes(d);
  std::ostringstream out;
  out << d.images.size() << " images in " << sizes.size() << (sizes.size() == 1 ? " group" : " groups")
      << " (largest: " << largest(sizes) << " images; a split keeps a group whole)\n";
  if (sizes.size() == 1 && d.images.size() > 1)
    out << "warning: every image is in group '" << sizes.begin()->first
        << "', so a split puts them all in one part: split with `labels split --group-by none`, or give the images a "
           "sequence (COCO `sequence`, or file names like NAME_0001)\n";
  return out.str();
}

std::vector<std::string> split_warnings(const Dataset& d, const SplitOptions& o) {
  std::vector<std::string> warnings;
  if (d.images.empty()) return warnings;
  const auto counts = count_splits(d);
  const auto sizes = o.by_group ? group_sizes(d) : std::map<std::string, std::size_t>{};
  const std::size_t group = o.by_group ? largest(sizes) : 1;
  double sum = 0;
  for (const auto& [_, r] : o.ratios) sum += r;
  const auto n = static_cast<double>(d.images.size());
  const std::string hint = o.by_group
                               ? " (groups of up to " + std::to_string(group) + " images, " +
                                     std::to_string(sizes.size()) + " groups: `--group-by none` splits image by image)"
                               : "";
  for (const auto& [name, ratio] : o.ratios) {
    const auto it = counts.images.find(name);
    const std::size_t got = it == counts.images.end() ? 0 : it->second;
    const double want = n * ratio / sum;
    std::ostringstream w;
    if (got == 0) {
      w << "split '" << name << "' is empty (" << std::llround(100 * ratio / sum) << " % asked)" << hint;
    } else if (std::abs(static_cast<double>(got) - want) > static_cast<double>(group)) {
      w << "split '" << name << "' holds " << got << " images (" << std::llround(100.0 * got / n) << " %), "
        << std::llround(100 * ratio / sum) << " % asked" << hint;
    } else {
      continue;
    }
    warnings.push_back(w.str());
  }
  return warnings;
}

}  // namespace timclr::annotations
