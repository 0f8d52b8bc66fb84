#include "liblearn/learners/learner.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "libdata/core/error.hpp"

namespace timclr::learn {

const LearnerInfo& find_learner(const std::string& name) {
  std::string known;
  for (const auto& l : learners()) {
    if (l.name == name) return l;
    known += (known.empty() ? "" : ", ") + l.name;
  }
  throw DataError("unknown learner '" + name + "' (known: " + known + "; see timclr pretrain --list-learners)");
}

nlohmann::json resolve_options(const LearnerInfo& info, const nlohmann::json& options) {
  nlohmann::json out = resolve_settings(info.options, options, "learner '" + info.name + "'");
  // The heads' widths follow the trunk's unless given: at --width 0.25 a 4096-wide MLP would
  // hold most of the model (an 8 MB encoder in 130-185 MB checkpoints).
  const double width = out.contains("width") ? out["width"].get<double>() : 1.0;
  for (const auto* key : {"mlp-hidden", "proj-dim"})
    if (out.contains(key) && !options.contains(key) && width != 1.0)
      out[key] = std::max<std::int64_t>(8, std::llround(out[key].get<double>() * width));
  return out;
}

std::vector<OptionDecl> encoder_options() {
  // --width, --fuse-at, --zero-init-residual: the encoder's own declarations.
  return merge_options(
      declarations(EncoderConfig::settings()),
      {
          {"mlp-hidden", 4096, "hidden width of the projector and predictor MLPs (x --width unless given)",
           at_least(1)},
          {"proj-dim", 256, "output width of the projector and predictor (x --width unless given)", at_least(1)},
          {"proj-layers", 2, "Linear layers in the projector", between(1, 8)},
          {"pred-layers", 2, "Linear layers in the predictor (momentum learners)", between(1, 8)},
      });
}

EncoderConfig encoder_config(const nlohmann::json& options) {
  EncoderConfig c;
  apply_settings(c, EncoderConfig::settings(), options);
  if (options.contains("unimodal-at")) {
    c.unimodal_at = options["unimodal-at"] == "c5" ? Block::c5 : c.fuse_at;
  } else {
    c.unimodal_at = options.value("modality", std::string("rgbd")) == "rgbd" ? c.fuse_at : Block::c5;
  }
  return c;
}

Needs needs_for(const std::string& modality) {
  if (modality == "rgbd") return {true, false, false};
  if (modality == "rgb") return {false, true, false};
  if (modality == "depth") return {false, false, true};
  throw DataError("unknown modality '" + modality + "' (expected rgb, depth or rgbd)");
}

torch::Tensor representation(const Representations& reps, const std::string& which) {
  if (which == "rgbd") return reps.rgbd;
  if (which == "rgb") return reps.rgb;
  if (which == "depth") return reps.depth;
  throw DataError("unknown representation '" + which + "'");
}

}  // namespace timclr::learn
