#include "liblearn/pretrain/pretrain_eval_job.hpp"

#include <set>

#include "libdata/augment/view_params.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/shards/shard_reader.hpp"
#include "liblearn/core/runtime.hpp"
#include "liblearn/pretrain/pair_sources.hpp"
#include "liblearn/pretrain/pretrain_job.hpp"
#include "liblearn/pretrain/pretrain_settings.hpp"
#include "liblearn/train/job_config.hpp"

namespace timclr::learn {

namespace fs = std::filesystem;

PretrainEvalReport run_pretrain_eval(const PretrainEvalRequest& r) {
  if (r.threads < 0 || r.threads > 1024) fail("--threads " + std::to_string(r.threads) + ": expected 0..1024");
  set_threads(r.threads);
  const auto run = load_pretrain_run(r.run);
  const auto& c = run.config;
  augment::AugmentConfig views;
  apply_settings(views, augment::AugmentConfig::settings(), c);
  const std::string cache = r.shards.empty() ? PretrainSettings::of(c).shards : r.shards;
  const int size = r.size > 0 ? r.size : views.size;
  // Where the run trained, unless told: a cuda run on a machine without a GPU fails naming it.
  const auto device = select_device(r.device.empty() ? RunnerSettings::of(c).device : r.device);
  shards::ShardReader reader(cache);
  const bool same_cache =
      file_digest(fs::path(cache) / shards::kManifestName) == c["cache"]["manifest_digest"].get<std::string>();
  const auto holdout = read_json(r.run / "holdout.json");
  const auto trained = holdout["trained_samples"].get<std::set<std::string>>();
  const auto held = holdout["held_out_samples"].get<std::set<std::string>>();
  std::vector<std::size_t> picked;
  for (std::size_t i = 0; i < reader.size(); ++i) {
    const auto& s = reader.meta(i).sample;
    const bool unseen = same_cache ? held.count(s) > 0 : trained.count(s) == 0;
    if (unseen != r.trained_videos) picked.push_back(i);
  }
  if (picked.size() > r.max_pairs) picked.resize(r.max_pairs);
  if (picked.size() < 2)
    throw DataError(cache + ": only " + std::to_string(picked.size()) +
                    " pairs from videos the run did not train on (train with a larger --holdout or pass "
                    "--shards with other videos)");
  SubsetPairs pairs(reader, picked);
  PretrainEvalReport report;
  report.trained_videos = r.trained_videos;
  report.pairs = picked.size();
  const auto random = make_learner(c);
  const auto scores =
      pair_retrieval({encoder_matcher(run.learner->encoder(), device), encoder_matcher(random->encoder(), device),
                      thumbnail_matcher(), histogram_matcher()},
                     pairs, size);
  report.trained = scores[0];
  report.random = scores[1];
  report.thumbnail = scores[2];
  report.histogram = scores[3];
  std::set<std::string> videos;
  for (auto i : picked) videos.insert(reader.meta(i).sample);
  report.videos = videos.size();
  report.json = {{"pairs", report.pairs},
                 {"scored", r.trained_videos ? "trained-on videos" : "held-out videos"},
                 {"videos", report.videos},
                 {"video_chance", report.trained.front().video_chance},
                 {"scores", nlohmann::json::array()}};
  for (std::size_t k = 0; k < report.trained.size(); ++k) {
    const auto& t = report.trained[k];
    const auto& z = report.random[k];
    report.json["scores"].push_back({{"representation", t.representation},
                                     {"top1", t.top1},
                                     {"top5", t.top5},
                                     {"video_top1", t.video_top1},
                                     {"random_top1", z.top1},
                                     {"random_top5", z.top5},
                                     {"random_video_top1", z.video_top1},
                                     {"thumbnail_top1", report.thumbnail[k].top1},
                                     {"thumbnail_top5", report.thumbnail[k].top5},
                                     {"thumbnail_video_top1", report.thumbnail[k].video_top1},
                                     {"histogram_top1", report.histogram[k].top1},
                                     {"histogram_top5", report.histogram[k].top5},
                                     {"histogram_video_top1", report.histogram[k].video_top1}});
  }
  report.json["baselines"] = {
      {"thumbnail",
       "views area-averaged to 8x8 (RGB ImageNet-normalised, depth in [0, 1]; rgbd: each centred, unit length), "
       "nearest by squared L2"},
      {"histogram",
       "joint 8x8x8 RGB histogram and 64-bin depth histogram, each summing to 1, nearest by intersection"}};
  if (!r.out.empty()) write_json_atomic(r.out, report.json);
  return report;
}

}  // namespace timclr::learn
