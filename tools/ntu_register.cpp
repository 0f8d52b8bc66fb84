// timclr ntu register: fit the depth->colour map of every setup+camera from the skeletons.
#include <cstdio>
#include <iostream>
#include <set>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/progress.hpp"
#include "libdata/ntu/indexer.hpp"
#include "libdata/registration/depth_to_color.hpp"
#include "tools/cli.hpp"
#include "tools/ntu_filter_options.hpp"

namespace timclr::cli {

int ntu_register(int argc, char** argv) {
  po::options_description options("options");
  std::string root, out, catalog_path;
  registration::FitOptions fit;
  options.add_options()("root", po::value(&root), "NTU RGB+D release root (indexed when --catalog is absent)")(
      "catalog", po::value(&catalog_path), "catalog.json from `timclr ntu index`")(
      "out", po::value(&out)->default_value("registration.json"), "output file")(
      "threshold", po::value(&fit.ransac_threshold)->default_value(3.0), "RANSAC inlier threshold (colour px)")(
      "max-joints", po::value(&fit.max_joints_per_key)->default_value(20000), "joints per setup+camera at most")(
      "threads", po::value(&fit.threads)->default_value(0), "worker threads (0 = all cores)");
  add_filter_options(options);
  auto parsed =
      parse(argc, argv, "timclr ntu register (--root DIR | --catalog catalog.json) [--out registration.json]", options);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    Progress terminal;
    fit.progress = &terminal;
    ntu::Catalog catalog;
    if (!catalog_path.empty()) {
      catalog = ntu::Catalog::from_json(read_json(catalog_path));
    } else if (!root.empty()) {
      ntu::IndexOptions o;
      o.root = root;
      o.filter = filter_from(parsed.vm);
      o.threads = fit.threads;
      o.progress = &terminal;
      catalog = ntu::index_catalog(o);
    } else {
      fail("give --root or --catalog");
    }
    const auto table = registration::fit_registration(catalog, fit);
    table.save(out);
    std::printf("setup+camera  source   joints  inliers  median px  p95 px\n");
    for (const auto& [key, m] : table.maps)
      std::printf("%-12s  %-7s %7ld  %7ld  %9.3f  %6.3f\n", key.c_str(), m.source.c_str(), m.joints_used, m.inliers,
                  m.median_residual, m.p95_residual);
    std::set<std::string> keys;
    for (const auto& e : catalog.samples) keys.insert(e.id.setup_camera());
    for (const auto& k : keys)
      if (!table.maps.count(k)) std::printf("%-12s  default (no usable skeleton joints)\n", k.c_str());
    std::cout << "wrote " << out << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
