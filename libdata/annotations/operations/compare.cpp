// Box-by-box comparison of two datasets (conversion checks, round-trip tests).
#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "libdata/annotations/operations/operations.hpp"

namespace timclr::annotations {

namespace {

struct NamedBox {
  std::string cls;
  double x, y, w, h;
  bool operator<(const NamedBox& o) const { return std::tie(cls, x, y, w, h) < std::tie(o.cls, o.x, o.y, o.w, o.h); }
};

std::map<std::string, std::vector<NamedBox>> boxes_by_image(const Dataset& d) {
  std::map<int, std::string> path;
  std::map<std::string, std::vector<NamedBox>> out;
  for (const auto& im : d.images) {
    path[im.id] = im.rgb;
    out[im.rgb];
  }
  for (const auto& a : d.annotations) {
    const Category* c = d.category(a.category_id);
    out[path[a.image_id]].push_back({c ? c->name : "?", a.x, a.y, a.w, a.h});
  }
  for (auto& [p, v] : out) std::sort(v.begin(), v.end());
  return out;
}

std::string show(const NamedBox& b) {
  return b.cls + " [" + std::to_string(b.x) + ", " + std::to_string(b.y) + ", " + std::to_string(b.w) + ", " +
         std::to_string(b.h) + "]";
}

}  // namespace

std::vector<std::string> box_differences(const Dataset& expected, const Dataset& actual, double tol) {
  std::vector<std::string> diffs;
  const auto e = boxes_by_image(expected), a = boxes_by_image(actual);
  for (const auto& [path, want] : e) {
    auto it = a.find(path);
    if (it == a.end()) {
      diffs.push_back(path + ": image missing");
      continue;
    }
    const auto& got = it->second;
    if (want.size() != got.size()) {
      diffs.push_back(path + ": " + std::to_string(want.size()) + " boxes expected, " + std::to_string(got.size()) +
                      " found");
      continue;
    }
    for (std::size_t k = 0; k < want.size(); ++k) {
      const NamedBox &w = want[k], &g = got[k];
      if (w.cls != g.cls || std::fabs(w.x - g.x) > tol || std::fabs(w.y - g.y) > tol || std::fabs(w.w - g.w) > tol ||
          std::fabs(w.h - g.h) > tol)
        diffs.push_back(path + ": expected " + show(w) + ", found " + show(g));
    }
  }
  for (const auto& [path, got] : a)
    if (!e.count(path)) diffs.push_back(path + ": unexpected image");
  return diffs;
}

}  // namespace timclr::annotations
