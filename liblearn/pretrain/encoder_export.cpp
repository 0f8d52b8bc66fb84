#include "liblearn/pretrain/encoder_export.hpp"

#include <algorithm>
#include <map>

#include "libdata/augment/view_transform.hpp"
#include "libdata/core/files.hpp"
#include "liblearn/io/state_dict.hpp"
#include "liblearn/pretrain/pretrain_job.hpp"
#include "liblearn/train/runner.hpp"

namespace timclr::learn {

ExportSummary export_encoder(const std::filesystem::path& run_dir, const std::filesystem::path& out) {
  const auto run = load_pretrain_run(run_dir);
  const auto encoder = run.learner->encoder();
  StateDict dict;
  dict.tensors = named_state(*encoder);
  // A unimodal learner trains one trunk: the others (and the fusion conv) are as initialised and
  // are left out, so that `finetune --init` never loads untrained weights as if pretrained.
  const auto reps = run.learner->representations();
  if (std::find(reps.begin(), reps.end(), "rgbd") == reps.end()) {
    std::map<std::string, torch::Tensor> kept;
    for (const auto& [name, t] : dict.tensors)
      for (const auto& r : reps)
        if (name.rfind(r + ".", 0) == 0) kept[name] = t;
    dict.tensors = std::move(kept);
  }
  const auto ckpt_meta = read_json(run_dir / "config.json");
  dict.metadata = {
      {"format", "timclr-encoder"},
      {"format_version", 2},
      {"learner", run.config["learner"]},
      {"width", encoder->config().width},
      {"fuse-at", block_name(encoder->config().fuse_at)},
      {"unimodal-at", block_name(encoder->config().unimodal_at)},
      {"depth-encoding", encoder->config().depth_encoding},
      {"representations", run.learner->representations()},
      {"input",
       {{"rgb", "RGB order, (v / 255 - mean) / std"},
        {"rgb_mean", {0.485, 0.456, 0.406}},
        {"rgb_std", {0.229, 0.224, 0.225}},
        {"depth", "min(millimetres / depth_scale_mm, 1)"},
        {"depth_scale_mm", static_cast<double>(augment::kDepthScaleMm)}}},
      {"cache_manifest_digest", run.config["cache"]["manifest_digest"]},
  };
  write_state_dict(out, dict);
  return {dict.tensors.size(), dict.metadata};
}

}  // namespace timclr::learn
