#include "liblearn/learners/learner.hpp"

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
  nlohmann::json out = nlohmann::json::object();
  for (const auto& d : info.options) out[d.name] = d.value;
  for (const auto& [name, value] : options.items()) {
    if (!out.contains(name)) throw DataError("learner '" + info.name + "' has no option --" + name);
    const auto& def = out[name];
    const bool same_kind =
        (def.is_number() && value.is_number() && (!def.is_number_integer() || value.is_number_integer())) ||
        (def.is_string() && value.is_string()) || (def.is_boolean() && value.is_boolean());
    if (!same_kind)
      throw DataError("learner '" + info.name + "': option --" + name + " wants a value like " + def.dump() + ", got " +
                      value.dump());
    out[name] = def.is_number_float() ? nlohmann::json(value.get<double>()) : value;
  }
  return out;
}

std::vector<OptionDecl> merge_options(std::vector<OptionDecl> a, const std::vector<OptionDecl>& b) {
  for (const auto& d : b) {
    bool replaced = false;
    for (auto& e : a)
      if (e.name == d.name) e = d, replaced = true;
    if (!replaced) a.push_back(d);
  }
  return a;
}

std::vector<OptionDecl> encoder_options() {
  return {
      {"width", 1.0, "ResNet-18 channel multiplier (1 = torchvision's network; 0.125 for quick CPU runs)"},
      {"fuse-at", "c3", "fusion point of the RGB and depth trunks: c3 (paper), c4 or c5"},
      {"mlp-hidden", 4096, "hidden width of the projector and predictor MLPs"},
      {"proj-dim", 256, "output width of the projector (and predictor)"},
      {"proj-layers", 2, "Linear layers in the projector"},
      {"pred-layers", 2, "Linear layers in the predictor (momentum learners)"},
  };
}

EncoderConfig encoder_config(const nlohmann::json& options) {
  EncoderConfig c;
  c.width = options.at("width").get<double>();
  c.fuse_at = parse_block(options.at("fuse-at").get<std::string>());
  if (c.fuse_at == Block::c1 || c.fuse_at == Block::c2) throw DataError("--fuse-at must be c3, c4 or c5");
  if (!(c.width > 0) || c.width > 8) throw DataError("--width must be in (0, 8]");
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
