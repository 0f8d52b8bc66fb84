// timclr pretrain eval: pair retrieval on held-out videos, trained encoder against its random
// initialisation and two matchers that learned nothing (the job: liblearn/pretrain/pretrain_eval_job.hpp).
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
    std::printf("%-10s %-8s %8s %8s %8s\n", "matcher", "repr", "top-1", "top-5", "video@1");
    const std::pair<const char*, const std::vector<learn::RetrievalScore>*> rows[] = {{"trained", &report.trained},
                                                                                      {"random", &report.random},
                                                                                      {"thumbnail", &report.thumbnail},
                                                                                      {"histogram", &report.histogram}};
    for (const auto& [name, scores] : rows)
      for (const auto& s : *scores)
        std::printf("%-10s %-8s %8.3f %8.3f %8.3f\n", name, s.representation.c_str(), s.top1, s.top5, s.video_top1);
    std::printf(
        "random: the same network at its initialisation; thumbnail: 8x8 views by L2; histogram: colour and "
        "depth histograms by intersection (matchers that learned nothing)\n");
    return 0;
  });
}

}  // namespace timclr::cli
