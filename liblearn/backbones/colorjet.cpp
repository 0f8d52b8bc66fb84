#include "liblearn/backbones/colorjet.hpp"

#include "libdata/core/error.hpp"

namespace timclr::learn {

torch::Tensor colorjet(const torch::Tensor& depth) {
  const auto v = depth.clamp(0, 1);
  const auto channel = [&](double centre) { return (1.5 - (4 * v - centre).abs()).clamp(0, 1); };
  const auto valid = (depth > 0).to(depth.dtype());
  return torch::cat({channel(3), channel(2), channel(1)}, 1) * valid;
}

const std::vector<std::string>& depth_encodings() {
  static const std::vector<std::string> names = {"raw", "colorjet"};
  return names;
}

std::int64_t depth_channels(const std::string& encoding) {
  if (encoding == "raw") return 1;
  if (encoding == "colorjet") return 3;
  throw DataError("--depth-encoding '" + encoding + "': expected raw or colorjet");
}

torch::Tensor encode_depth(const torch::Tensor& depth, const std::string& encoding) {
  return encoding == "colorjet" ? colorjet(depth) : depth;
}

}  // namespace timclr::learn
