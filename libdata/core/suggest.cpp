#include "libdata/core/suggest.hpp"

#include <algorithm>
#include <numeric>

namespace timclr {

std::size_t edit_distance(const std::string& a, const std::string& b) {
  // Optimal string alignment: three rows of the dynamic-programming table.
  std::vector<std::size_t> before(b.size() + 1), prev(b.size() + 1), cur(b.size() + 1);
  std::iota(prev.begin(), prev.end(), std::size_t{0});
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) cur[j] = std::min(cur[j], before[j - 2] + 1);
    }
    before.swap(prev);
    prev.swap(cur);
  }
  return prev[b.size()];
}

std::vector<std::string> nearest(const std::string& typed, const std::vector<std::string>& candidates) {
  if (typed.empty()) return {};
  std::vector<std::pair<std::size_t, std::size_t>> scored;  // (distance, index)
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    const std::string& c = candidates[k];
    const std::size_t d = edit_distance(typed, c);
    const std::size_t limit = std::max<std::size_t>(2, std::min(typed.size(), c.size()) / 3);
    const bool prefix = typed.size() >= 2 && c.compare(0, typed.size(), typed) == 0;
    if (d <= limit || prefix) scored.emplace_back(prefix ? 0 : d, k);
  }
  std::stable_sort(scored.begin(), scored.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<std::string> out;
  for (const auto& [d, k] : scored) {
    if (d > scored.front().first) break;  // only the best distance, as git lists them
    if (std::find(out.begin(), out.end(), candidates[k]) == out.end()) out.push_back(candidates[k]);
  }
  return out;
}

std::string did_you_mean(const std::vector<std::string>& matches, const std::string& prefix) {
  if (matches.empty()) return "";
  std::string s = " (did you mean ";
  const std::size_t n = std::min<std::size_t>(matches.size(), 3);
  for (std::size_t k = 0; k < n; ++k) {
    if (k) s += k + 1 == n ? " or " : ", ";
    s += "'" + prefix + matches[k] + "'";
  }
  return s + "?)";
}

}  // namespace timclr
