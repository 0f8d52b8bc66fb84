#include "libdata/core/glob.hpp"

#include <fnmatch.h>

#include <algorithm>
#include <cctype>

#include "libdata/core/error.hpp"

namespace timclr {

namespace fs = std::filesystem;

namespace {

// "a{b,c}d{e,f}" -> abde, abdf, acde, acdf (nested braces too).
std::vector<std::string> expand_braces(const std::string& p) {
  const auto open = p.find('{');
  if (open == std::string::npos) return {p};
  int depth = 0;
  std::size_t close = open;
  std::vector<std::size_t> commas;
  for (std::size_t i = open; i < p.size(); ++i) {
    if (p[i] == '{') ++depth;
    if (p[i] == '}' && --depth == 0) {
      close = i;
      break;
    }
    if (p[i] == ',' && depth == 1) commas.push_back(i);
  }
  if (close == open) return {p};  // unbalanced: literal
  std::vector<std::string> out;
  std::size_t start = open + 1;
  commas.push_back(close);
  for (const auto c : commas) {
    for (auto& tail : expand_braces(p.substr(0, open) + p.substr(start, c - start) + p.substr(close + 1)))
      out.push_back(std::move(tail));
    start = c + 1;
  }
  return out;
}

}  // namespace

bool glob_match(const std::string& pattern, const std::string& text, bool slashes) {
  for (const auto& p : expand_braces(pattern))
    if (fnmatch(p.c_str(), text.c_str(), slashes ? 0 : FNM_PATHNAME) == 0) return true;
  return false;
}

bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      const auto x = a.substr(i, ie - i), y = b.substr(j, je - j);
      const auto xs = x.substr(std::min(x.find_first_not_of('0'), x.size()));
      const auto ys = y.substr(std::min(y.find_first_not_of('0'), y.size()));
      if (xs.size() != ys.size()) return xs.size() < ys.size();
      if (xs != ys) return xs < ys;
      i = ie, j = je;
      continue;
    }
    if (a[i] != b[j]) return a[i] < b[j];
    ++i, ++j;
  }
  return a.size() - i < b.size() - j;
}

std::vector<std::string> files_under(const fs::path& root) {
  std::vector<std::string> out;
  std::error_code ec;
  fs::recursive_directory_iterator it(root, fs::directory_options::skip_permission_denied, ec), end;
  if (ec) fail(Where(root.string()), "cannot list the folder (" + ec.message() + ")");
  for (; it != end; it.increment(ec)) {
    if (ec) break;
    const auto name = it->path().filename().string();
    if (!name.empty() && name[0] == '.') {
      if (it->is_directory()) it.disable_recursion_pending();
      continue;
    }
    if (it->is_regular_file()) out.push_back(it->path().lexically_relative(root).generic_string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace timclr
