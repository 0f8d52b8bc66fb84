#include "liblearn/detect/myolov4.hpp"

#include <cmath>

#include "libdata/core/error.hpp"
#include "liblearn/backbones/memory_format.hpp"

namespace timclr::learn {

namespace nn = torch::nn;

namespace {

// Appends conv (no bias) + BN + LeakyReLU(0.1), YOLOv4's neck unit, to `s`.
nn::Sequential& add_cbl(nn::Sequential& s, std::int64_t in, std::int64_t out, std::int64_t k, std::int64_t stride = 1) {
  s->push_back(nn::Conv2d(nn::Conv2dOptions(in, out, k).stride(stride).padding(k / 2).bias(false)));
  s->push_back(BatchNorm(out));
  s->push_back(nn::LeakyReLU(nn::LeakyReLUOptions().negative_slope(0.1)));
  return s;
}

// One conv unit, or two in a row (in -> mid with k1, mid -> out with k2).
nn::Sequential cbl(std::int64_t in, std::int64_t out, std::int64_t k, std::int64_t stride = 1) {
  nn::Sequential s;
  return add_cbl(s, in, out, k, stride);
}
nn::Sequential cbl2(std::int64_t in, std::int64_t mid, std::int64_t k1, std::int64_t out, std::int64_t k2) {
  nn::Sequential s;
  add_cbl(s, in, mid, k1);
  return add_cbl(s, mid, out, k2);
}

std::int64_t scaled(std::int64_t c, double width) {
  return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::llround(c * width)));
}

}  // namespace

void validate(const DetectorConfig& c) {
  if (c.modality != "rgb" && c.modality != "depth" && c.modality != "rgbd")
    throw DataError("--modality '" + c.modality + "': expected rgb, depth or rgbd");
  depth_channels(c.depth_encoding);  // DataError for another encoding
  if (c.classes < 1) throw DataError("a detector needs at least one class");
  if (c.anchors.size() != kAnchorsPerScale * kDetectionScales)
    throw DataError("a detector needs " + std::to_string(kAnchorsPerScale * kDetectionScales) + " anchors, got " +
                    std::to_string(c.anchors.size()));
  for (const auto& a : c.anchors)
    if (!(a[0] > 0 && a[1] > 0 && std::isfinite(a[0]) && std::isfinite(a[1])))
      throw DataError("anchor sizes must be positive and finite");
  if (!(c.width > 0)) throw DataError("--width must be positive");
  if (static_cast<int>(c.fuse_at) < static_cast<int>(Block::c3))
    throw DataError("--fuse-at " + block_name(c.fuse_at) + ": expected c3, c4 or c5");
}

MYoloV4Impl::MYoloV4Impl(DetectorConfig config) : config_(std::move(config)) {
  validate(config_);
  const double w = config_.width;
  const bool rgb = config_.modality != "depth", depth = config_.modality != "rgb";
  const int fuse = static_cast<int>(config_.fuse_at);
  const bool fused = rgb && depth;
  // Unimodal trunks run to the fusion point (c3) or to C4.
  const Block last = fused && fuse == 3 ? Block::c3 : Block::c4;
  if (rgb) rgb_trunk = register_module("rgb", ResNetTrunk(Block::c1, last, 3, w));
  if (depth)
    depth_trunk = register_module("depth", ResNetTrunk(Block::c1, last, depth_channels(config_.depth_encoding), w));
  const auto c3 = block_channels(Block::c3, w), c4 = block_channels(Block::c4, w);
  if (fused) {
    if (fuse <= 4) fusion = register_module("fusion", FusionUnit(block_channels(config_.fuse_at, w)));
    if (fuse == 3) fused_trunk = register_module("rgbd", ResNetTrunk(Block::c4, Block::c4, c3, w));
    if (fuse >= 4) join3 = register_module("join3", FusionUnit(c3));
    if (fuse == 5) join4 = register_module("join4", FusionUnit(c4));
  }
  init_resnet_weights(*this);

  const auto n3 = scaled(128, w), n4 = scaled(256, w);
  auto neck = std::make_shared<nn::Module>();
  spp_pre = neck->register_module("spp_pre", cbl(c4, n4, 1));
  spp_post = neck->register_module("spp_post", cbl(4 * n4, n4, 1));
  td_reduce = neck->register_module("td_reduce", cbl(n4, n3, 1));
  lateral3 = neck->register_module("lateral3", cbl(c3, n3, 1));
  td_block = neck->register_module("td_block", cbl2(2 * n3, n3, 1, n3, 3));
  bu_down = neck->register_module("bu_down", cbl(n3, n4, 3, 2));
  bu_block = neck->register_module("bu_block", cbl2(2 * n4, n4, 1, n4, 3));
  register_module("neck", neck);
  auto head = std::make_shared<nn::Module>();
  const std::int64_t outputs = kAnchorsPerScale * (5 + config_.classes);
  const std::array<std::int64_t, kDetectionScales> in{n3, n4};
  for (int s = 0; s < kDetectionScales; ++s) {
    heads[s] = cbl(in[s], 2 * in[s], 3);
    heads[s]->push_back(nn::Conv2d(nn::Conv2dOptions(2 * in[s], outputs, 1)));
    head->register_module("p" + std::to_string(s == 0 ? 3 : 4), heads[s]);
  }
  register_module("head", head);

  // Prior biases (YOLOv5's): objectness starts near 8 objects per image at prior_size, classes
  // near 0.6 / (classes - 0.99), so the first steps are not spent unlearning 0.5 everywhere.
  torch::NoGradGuard no_grad;
  for (int s = 0; s < kDetectionScales; ++s) {
    auto* last_conv = heads[s]->ptr(3)->as<nn::Conv2d>();
    const double cells = std::pow(static_cast<double>(config_.prior_size) / kDetectionStrides[s], 2.0);
    auto bias = last_conv->bias.view({kAnchorsPerScale, -1});
    bias.zero_();
    bias.select(1, 4).fill_(std::log(8.0 / cells));
    bias.narrow(1, 5, config_.classes).fill_(std::log(0.6 / (static_cast<double>(config_.classes) - 0.99)));
  }
}

torch::Tensor MYoloV4Impl::encode_depth(const torch::Tensor& depth) const {
  return learn::encode_depth(depth, config_.depth_encoding);
}

std::vector<std::shared_ptr<nn::Module>> MYoloV4Impl::mfef_modules() const {
  std::vector<std::shared_ptr<nn::Module>> out;
  for (const auto& m : {rgb_trunk.ptr(), depth_trunk.ptr(), fused_trunk.ptr()})
    if (m) out.push_back(m);
  for (const auto& m : {fusion.ptr(), join3.ptr(), join4.ptr()})
    if (m) out.push_back(m);
  return out;
}

void MYoloV4Impl::set_memory_format(at::MemoryFormat format) {
  set_weights_memory_format(*this, format);
  memory_format_ = format;
}

bool MYoloV4Impl::channels_last_pays(std::int64_t batch, std::int64_t side) const {
  if (batch > 1) return true;
  // The smallest conv inputs are the stride-16 maps of 256w channels (C4, the neck at P4).
  const auto cells = (side / 16) * (side / 16);
  return cells * std::min(block_channels(Block::c4, config_.width), scaled(256, config_.width)) > 20480;
}

DetectorOutput MYoloV4Impl::forward(const torch::Tensor& rgb_in, const torch::Tensor& depth_in) {
  const auto layout = [&](const torch::Tensor& x) { return x.defined() ? x.contiguous(memory_format_) : x; };
  const auto rgb = layout(rgb_in), depth = layout(depth_in);
  torch::Tensor m3, m4;
  const auto cat = [](const torch::Tensor& a, const torch::Tensor& b) { return torch::cat({a, b}, 1); };
  if (rgb_trunk && depth_trunk) {
    const auto r = rgb_trunk->forward_blocks(rgb);  // C1, C2, C3[, C4]
    const auto d = depth_trunk->forward_blocks(encode_depth(depth));
    switch (static_cast<int>(config_.fuse_at)) {
      case 3:
        m3 = fusion->forward(r[2], d[2]);
        m4 = fused_trunk->forward(m3);
        break;
      case 4:
        m3 = join3->forward(r[2], d[2]);
        m4 = fusion->forward(r[3], d[3]);
        break;
      default:
        m3 = join3->forward(r[2], d[2]);
        m4 = join4->forward(r[3], d[3]);
    }
  } else {
    const auto maps = rgb_trunk ? rgb_trunk->forward_blocks(rgb) : depth_trunk->forward_blocks(encode_depth(depth));
    m3 = maps[2];
    m4 = maps[3];
  }
  // SPP: stride-1 max-pools 5, 9, 13 beside the map itself.
  auto x = spp_pre->forward(m4);
  x = spp_post->forward(
      torch::cat({x, torch::max_pool2d(x, 5, 1, 2), torch::max_pool2d(x, 9, 1, 4), torch::max_pool2d(x, 13, 1, 6)}, 1));
  const auto p4 = x;
  // PAN: top-down into C3, then bottom-up back to C4.
  const auto up = torch::upsample_nearest2d(td_reduce->forward(p4), {m3.size(2), m3.size(3)});
  const auto p3 = td_block->forward(cat(lateral3->forward(m3), up));
  const auto q4 = bu_block->forward(cat(bu_down->forward(p3), p4));
  DetectorOutput out;
  const std::array<torch::Tensor, kDetectionScales> features{p3, q4};
  for (int s = 0; s < kDetectionScales; ++s) {
    const auto y = heads[s]->forward(features[s]);
    const auto b = y.size(0), h = y.size(2), w = y.size(3);
    out.maps[s] = y.view({b, kAnchorsPerScale, 5 + config_.classes, h, w}).permute({0, 1, 3, 4, 2}).contiguous();
  }
  return out;
}

const std::vector<Setting<DetectorConfig>>& DetectorConfig::settings() {
  using C = DetectorConfig;
  static const std::vector<Setting<C>> rows = {
      setting("modality", &C::modality, "rgbd (MYOLOv4), rgb (YOLOv4 on RGB) or depth",
              one_of({"rgbd", "rgb", "depth"})),
      setting("depth-encoding", &C::depth_encoding,
              "raw (1 channel) or colorjet (depth as a ColorJet image: CJ-MYOLOv4)", one_of({"raw", "colorjet"})),
      fuse_at_setting(&C::fuse_at),
      setting("width", &C::width, "channel multiplier of trunks and neck (1 = ResNet-18; match the export's)",
              between(0, 8, true)),
  };
  return rows;
}

const std::vector<OptionDecl>& detector_options() {
  static const std::vector<OptionDecl> options =
      merge_options(declarations(DetectorConfig::settings()),
                    {{"anchors", "", "6 anchors w,h,... in pixels at --size (empty = k-means on the training boxes)"}});
  return options;
}

}  // namespace timclr::learn
