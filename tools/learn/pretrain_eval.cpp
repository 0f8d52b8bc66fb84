// timclr pretrain eval: label-free check of a pretraining run, pair retrieval on held-out videos
// for the trained encoder and for the same network at its random initialisation.
#include <cstdio>
#include <iostream>
#include <set>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/shards/shard_reader.hpp"
#include "liblearn/eval/retrieval.hpp"
#include "liblearn/pretrain/pair_sources.hpp"
#include "liblearn/pretrain/pretrain_job.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

int pretrain_eval(int argc, char** argv) {
  po::options_description options("options");
  options.add_options()("run", po::value<std::string>()->required(), "pretraining run directory")(
      "shards", po::value<std::string>(), "pair cache to take held-out pairs from (default: the run's)")(
      "max-pairs", po::value<std::size_t>()->default_value(512), "candidates N (the first N held-out pairs)")(
      "trained-videos", po::bool_switch(),
      "score pairs of the videos the run trained on instead (a memorisation check: compare with held-out)")(
      "size", po::value<int>(), "view side (default: the run's --size)")("out", po::value<std::string>(),
                                                                         "write the scores as JSON");
  po::positional_options_description positional;
  positional.add("run", 1);
  auto parsed = parse(argc, argv,
                      "timclr pretrain eval RUN_DIR [--shards CACHE] [--max-pairs N] [--size S] [--trained-videos] "
                      "[--out metrics.json]",
                      options, positional);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    const std::filesystem::path run_dir = parsed.vm["run"].as<std::string>();
    const auto run = learn::load_pretrain_run(run_dir);
    const auto& c = run.config;
    const std::string cache =
        parsed.vm.count("shards") ? parsed.vm["shards"].as<std::string>() : c["shards"].get<std::string>();
    const int size = parsed.vm.count("size") ? parsed.vm["size"].as<int>() : c["size"].get<int>();
    shards::ShardReader reader(cache);
    const bool same_cache = file_digest(std::filesystem::path(cache) / shards::kManifestName) ==
                            c["cache"]["manifest_digest"].get<std::string>();
    const auto holdout = read_json(run_dir / "holdout.json");
    const bool trained_videos = parsed.vm["trained-videos"].as<bool>();
    const auto trained = holdout["trained_samples"].get<std::set<std::string>>();
    const auto held = holdout["held_out_samples"].get<std::set<std::string>>();
    std::vector<std::size_t> picked;
    for (std::size_t i = 0; i < reader.size(); ++i) {
      const auto& s = reader.meta(i).sample;
      const bool unseen = same_cache ? held.count(s) > 0 : trained.count(s) == 0;
      if (unseen != trained_videos) picked.push_back(i);
    }
    const auto max_pairs = parsed.vm["max-pairs"].as<std::size_t>();
    if (picked.size() > max_pairs) picked.resize(max_pairs);
    if (picked.size() < 2)
      throw DataError(cache + ": only " + std::to_string(picked.size()) +
                      " pairs from videos the run did not train on (train with a larger --holdout or pass "
                      "--shards with other videos)");
    learn::SubsetPairs pairs(reader, picked);
    const torch::Device device = c["device"] == "cuda" && torch::cuda::is_available() ? torch::kCUDA : torch::kCPU;
    const auto trained_scores = learn::pair_retrieval(run.learner->encoder(), pairs, size, device);
    const auto random = learn::make_learner(c);
    const auto random_scores = learn::pair_retrieval(random->encoder(), pairs, size, device);
    std::set<std::string> videos;
    for (auto i : picked) videos.insert(reader.meta(i).sample);
    std::printf("pair retrieval on %zu %s pairs from %zu videos (chance top-1 %.3f, top-5 %.3f, video top-1 %.3f)\n",
                picked.size(), trained_videos ? "trained-on" : "held-out", videos.size(), 1.0 / picked.size(),
                std::min(1.0, 5.0 / picked.size()), trained_scores.front().video_chance);
    std::printf("%-8s %10s %10s %10s %12s %12s %12s\n", "repr", "top-1", "top-5", "video@1", "random top-1",
                "random top-5", "random vid@1");
    nlohmann::json out = {{"pairs", picked.size()},
                          {"scored", trained_videos ? "trained-on videos" : "held-out videos"},
                          {"videos", videos.size()},
                          {"video_chance", trained_scores.front().video_chance},
                          {"scores", nlohmann::json::array()}};
    for (std::size_t r = 0; r < trained_scores.size(); ++r) {
      const auto& t = trained_scores[r];
      const auto& z = random_scores[r];
      std::printf("%-8s %10.3f %10.3f %10.3f %12.3f %12.3f %12.3f\n", t.representation.c_str(), t.top1, t.top5,
                  t.video_top1, z.top1, z.top5, z.video_top1);
      out["scores"].push_back({{"representation", t.representation},
                               {"top1", t.top1},
                               {"top5", t.top5},
                               {"video_top1", t.video_top1},
                               {"random_top1", z.top1},
                               {"random_top5", z.top5},
                               {"random_video_top1", z.video_top1}});
    }
    if (parsed.vm.count("out")) write_json_atomic(parsed.vm["out"].as<std::string>(), out);
    return 0;
  });
}

}  // namespace timclr::cli
