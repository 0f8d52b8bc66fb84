#include "libdata/core/untrusted_input.hpp"

#include "libdata/core/files.hpp"

namespace timclr {

bool resolves_inside(const std::filesystem::path& root, const std::filesystem::path& path) {
  std::error_code ec;
  const fs::path r = fs::weakly_canonical(fs::absolute(root), ec);
  if (ec) return false;
  const fs::path p = fs::weakly_canonical(fs::absolute(path), ec);
  if (ec) return false;
  const std::string rel = p.lexically_relative(r).string();
  return rel == "." || stays_inside_root(rel);
}

std::string excerpt(const std::string& text, std::size_t max) {
  std::string out;
  for (std::size_t i = 0; i < text.size() && i < max; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    out += (c >= 32 && c < 127) ? static_cast<char>(c) : '?';
  }
  return text.size() > max ? out + "..." : out;
}

}  // namespace timclr
