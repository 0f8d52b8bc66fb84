// Merging datasets into one record over a common root.
#include <set>

#include "libdata/annotations/operations/operations.hpp"
#include "libdata/core/error.hpp"

namespace timclr::annotations {

namespace {

fs::path common_root(const std::vector<Dataset>& ds) {
  fs::path common = fs::absolute(ds.front().root).lexically_normal();
  for (const auto& d : ds) {
    const fs::path r = fs::absolute(d.root).lexically_normal();
    fs::path shared;
    for (auto a = common.begin(), b = r.begin(); a != common.end() && b != r.end() && *a == *b; ++a, ++b) shared /= *a;
    common = shared;
  }
  return common;
}

std::string rebase(const std::string& rel, const fs::path& from, const fs::path& to) {
  if (rel.empty()) return rel;
  return (fs::absolute(from).lexically_normal() / rel).lexically_normal().lexically_relative(to).generic_string();
}

}  // namespace

Dataset merge(const std::vector<Dataset>& ds, const std::string& name) {
  if (ds.empty()) fail("merge: no datasets given");
  Dataset out;
  out.name = name;
  out.root = common_root(ds);
  std::set<std::string> paths;
  for (std::size_t k = 0; k < ds.size(); ++k) {
    const Dataset& d = ds[k];
    std::map<int, int> cat, img;
    for (const auto& c : d.categories) cat[c.id] = out.ensure_category(c.name, c.supercategory);
    for (const auto& im : d.images) {
      Image m = im;
      m.rgb = rebase(im.rgb, d.root, out.root);
      m.depth = rebase(im.depth, d.root, out.root);
      m.depth_jet = rebase(im.depth_jet, d.root, out.root);
      if (!paths.insert(m.rgb).second)
        fail("merge: image " + m.rgb + " appears twice (dataset " + std::to_string(k + 1) + ", '" + d.name + "')");
      // Groups keep their source's name so that equal sequence names from two sources stay apart.
      if (!m.group.empty()) m.group = d.name + "/" + m.group;
      img[im.id] = out.add_image(std::move(m));
    }
    for (const auto& a : d.annotations) {
      Annotation b = a;
      b.image_id = img.at(a.image_id);
      b.category_id = cat.at(a.category_id);
      out.add_annotation(std::move(b));
    }
  }
  return out;
}

}  // namespace timclr::annotations
