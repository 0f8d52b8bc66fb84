#include "liblearn/dist/same_settings.hpp"

#include <algorithm>
#include <cstring>
#include <vector>

#include "libdata/core/error.hpp"

namespace timclr::learn::dist {

namespace {

// The settings flattened one level: "width" or "learner-options/width" -> value.
std::map<std::string, nlohmann::json> flatten(const nlohmann::json& settings) {
  std::map<std::string, nlohmann::json> out;
  for (const auto& [k, v] : settings.items()) {
    if (v.is_object()) {
      for (const auto& [k2, v2] : v.items()) out[k2] = v2;
    } else {
      out[k] = v;
    }
  }
  return out;
}

std::string shown(const std::map<std::string, nlohmann::json>& s, const std::string& key) {
  const auto it = s.find(key);
  return it == s.end() ? std::string("(not set)") : it->second.dump();
}

}  // namespace

void check_same_settings(Group& group, const nlohmann::json& settings, const std::set<std::string>& ignored,
                         const torch::Device& device) {
  nlohmann::json mine = settings;
  for (const auto& k : ignored) mine.erase(k);
  const std::string text = mine.dump();
  const auto world = group.world_size();
  const auto length = torch::full({1}, static_cast<std::int64_t>(text.size()), torch::dtype(torch::kLong));
  const auto lengths = group.all_gather(length.to(device), "all-gather of the settings' lengths").cpu();
  std::int64_t longest = 0;
  for (int r = 0; r < world; ++r) longest = std::max(longest, lengths[r].item<std::int64_t>());
  auto bytes = torch::zeros({longest}, torch::dtype(torch::kUInt8));
  std::memcpy(bytes.data_ptr<std::uint8_t>(), text.data(), text.size());
  const auto all = group.all_gather(bytes.to(device), "all-gather of the settings").cpu().contiguous();
  std::vector<std::string> texts;
  for (int r = 0; r < world; ++r)
    texts.emplace_back(reinterpret_cast<const char*>(all.data_ptr<std::uint8_t>()) + r * longest,
                       static_cast<std::size_t>(lengths[r].item<std::int64_t>()));
  for (int r = 1; r < world; ++r) {
    if (texts[static_cast<std::size_t>(r)] == texts[0]) continue;
    const auto zero = flatten(nlohmann::json::parse(texts[0]));
    const auto other = flatten(nlohmann::json::parse(texts[static_cast<std::size_t>(r)]));
    std::set<std::string> keys;
    for (const auto& [k, _] : zero) keys.insert(k);
    for (const auto& [k, _] : other) keys.insert(k);
    for (const auto& k : keys) {
      if (shown(zero, k) == shown(other, k)) continue;
      const std::string what = k == "cache" ? std::string("the cache (its manifest.json)") : "--" + k;
      throw DataError("distributed: the ranks were started with different settings: " + what + " is " + shown(zero, k) +
                      " on rank 0 but " + shown(other, k) + " on rank " + std::to_string(r) +
                      " (start every rank with the same command and files)");
    }
    throw DataError("distributed: the ranks were started with different settings (rank 0 and rank " +
                    std::to_string(r) + ")");
  }
}

}  // namespace timclr::learn::dist
