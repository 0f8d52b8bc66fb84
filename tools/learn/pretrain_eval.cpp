// timclr pretrain eval: pair retrieval on held-out videos, trained encoder against its random
// initialisation (the job: liblearn/pretrain/pretrain_eval_job.hpp).
#include <algorithm>
#include <cstdio>

#include "libdata/core/error.hpp"
#include "liblearn/pretrain/pretrain_eval_job.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

int pretrain_eval(int argc, char** argv) {
  learn::PretrainEvalRequest r;
  std::string run;
  po::options_description options("options");
  options.add_options()("run", po::value(&run)->required(), "pretraining run directory")(
      "shards", po::value(&r.shards), "pair cache to take held-out pairs from (default: the run's)")(
      "max-pairs", po::value(&r.max_pairs)->default_value(512), "candidates N (the first N held-out pairs)")(
      "trained-videos", po::bool_switch(&r.trained_videos),
      "score pairs of the videos the run trained on instead (a memorisation check: compare with held-out)")(
      "size", po::value(&r.size), "view side (default: the run's --size)")("device", po::value(&r.device),
                                                                           "cpu or cuda (default: the run's)")(
      "threads", po::value(&r.threads)->default_value(0), "libtorch threads (0 = one per core)")(
      "out", po::value(&r.out), "write the scores as JSON");
  po::positional_options_description positional;
  positional.add("run", 1);
  auto parsed = parse(argc, argv,
                      "timclr pretrain eval RUN_DIR [--shards CACHE] [--max-pairs N] [--size S] [--trained-videos] "
                      "[--device cpu|cuda] [--threads N] [--out metrics.json]",
                      options, positional);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    if (parsed.vm.count("size") && r.size < 32) fail("--size " + std::to_string(r.size) + ": expected at least 32");
    r.run = run;
    const auto report = learn::run_pretrain_eval(r);
    const double n = static_cast<double>(report.pairs);
    std::printf("pair retrieval on %zu %s pairs from %zu videos (chance top-1 %.3f, top-5 %.3f, video top-1 %.3f)\n",
                report.pairs, report.trained_videos ? "trained-on" : "held-out", report.videos, 1.0 / n,
                std::min(1.0, 5.0 / n), report.trained.front().video_chance);
    std::printf("%-8s %10s %10s %10s %12s %12s %12s\n", "repr", "top-1", "top-5", "video@1", "random top-1",
                "random top-5", "random vid@1");
    for (std::size_t k = 0; k < report.trained.size(); ++k) {
      const auto& t = report.trained[k];
      const auto& z = report.random[k];
      std::printf("%-8s %10.3f %10.3f %10.3f %12.3f %12.3f %12.3f\n", t.representation.c_str(), t.top1, t.top5,
                  t.video_top1, z.top1, z.top5, z.video_top1);
    }
    return 0;
  });
}

}  // namespace timclr::cli
