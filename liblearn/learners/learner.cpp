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

namespace {
std::string number(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}
}  // namespace

std::string OptionRange::describe() const {
  if (!choices.empty()) {
    std::string all;
    for (const auto& c : choices) all += (all.empty() ? "" : ", ") + c;
    return "one of " + all;
  }
  if (min && max)
    return std::string(min_open ? "(" : "[") + number(*min) + ", " + number(*max) + (max_open ? ")" : "]");
  if (min) return std::string(min_open ? "> " : ">= ") + number(*min);
  if (max) return std::string(max_open ? "< " : "<= ") + number(*max);
  return "any value";
}

OptionRange at_least(double lo) {
  OptionRange r;
  r.min = lo;
  return r;
}

OptionRange above(double lo) {
  OptionRange r;
  r.min = lo;
  r.min_open = true;
  return r;
}

OptionRange between(double lo, double hi, bool lo_open, bool hi_open) {
  OptionRange r;
  r.min = lo;
  r.max = hi;
  r.min_open = lo_open;
  r.max_open = hi_open;
  return r;
}

OptionRange one_of(std::vector<std::string> names) {
  OptionRange r;
  r.choices = std::move(names);
  return r;
}

nlohmann::json typed_option(const OptionDecl& d, const nlohmann::json& v, const std::string& owner) {
  const auto& def = d.value;
  const bool ok = (def.is_number() && v.is_number() && (!def.is_number_integer() || v.is_number_integer())) ||
                  (def.is_string() && v.is_string()) || (def.is_boolean() && v.is_boolean());
  if (!ok) throw DataError(owner + ": --" + d.name + " wants a value like " + def.dump() + ", got " + v.dump());
  const auto& r = d.range;
  bool inside = true;
  if (v.is_number()) {
    const double x = v.get<double>();
    inside = std::isfinite(x) && (!r.min || (r.min_open ? x > *r.min : x >= *r.min)) &&
             (!r.max || (r.max_open ? x < *r.max : x <= *r.max));
  } else if (v.is_string() && !r.choices.empty()) {
    inside = std::find(r.choices.begin(), r.choices.end(), v.get<std::string>()) != r.choices.end();
  }
  if (!inside) {
    // JSON has no NaN or infinity (dump() writes null): say what was given.
    std::string shown = v.is_string() ? v.get<std::string>() : v.dump();
    if (v.is_number_float() && !std::isfinite(v.get<double>()))
      shown = std::isnan(v.get<double>()) ? "nan" : (v.get<double>() > 0 ? "inf" : "-inf");
    throw DataError(owner + ": --" + d.name + " " + shown + " is out of range: expected " + r.describe());
  }
  return def.is_number_float() ? nlohmann::json(v.get<double>()) : v;
}

nlohmann::json resolve_options(const LearnerInfo& info, const nlohmann::json& options) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& d : info.options) out[d.name] = d.value;
  for (const auto& [name, value] : options.items()) {
    const auto it =
        std::find_if(info.options.begin(), info.options.end(), [&](const OptionDecl& d) { return d.name == name; });
    if (it == info.options.end()) throw DataError("learner '" + info.name + "' has no option --" + name);
    out[name] = typed_option(*it, value, "learner '" + info.name + "'");
  }
  // The heads' widths follow the trunk's unless given: at --width 0.25 a 4096-wide MLP would
  // hold most of the model (an 8 MB encoder in 130-185 MB checkpoints).
  const double width = out.contains("width") ? out["width"].get<double>() : 1.0;
  for (const auto* key : {"mlp-hidden", "proj-dim"})
    if (out.contains(key) && !options.contains(key) && width != 1.0)
      out[key] = std::max<std::int64_t>(8, std::llround(out[key].get<double>() * width));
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
      {"width", 1.0, "ResNet-18 channel multiplier (1 = torchvision's network; 0.125 for quick CPU runs)",
       between(0, 8, true)},
      {"fuse-at", "c3", "fusion point of the RGB and depth backbones: c3 (paper), c4 or c5",
       one_of({"c3", "c4", "c5"})},
      {"zero-init-residual", true, "each residual block's last BN weight starts at 0 (moco-v3's ResNets; false: 1)"},
      {"mlp-hidden", 4096, "hidden width of the projector and predictor MLPs (x --width unless given)", at_least(1)},
      {"proj-dim", 256, "output width of the projector and predictor (x --width unless given)", at_least(1)},
      {"proj-layers", 2, "Linear layers in the projector", between(1, 8)},
      {"pred-layers", 2, "Linear layers in the predictor (momentum learners)", between(1, 8)},
  };
}

EncoderConfig encoder_config(const nlohmann::json& options) {
  EncoderConfig c;
  c.width = options.at("width").get<double>();
  c.fuse_at = parse_block(options.at("fuse-at").get<std::string>());
  if (c.fuse_at == Block::c1 || c.fuse_at == Block::c2) throw DataError("--fuse-at must be c3, c4 or c5");
  if (!(c.width > 0) || c.width > 8) throw DataError("--width must be in (0, 8]");
  c.zero_init_residual = options.value("zero-init-residual", true);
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
