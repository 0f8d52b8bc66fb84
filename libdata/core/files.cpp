#include "libdata/core/files.hpp"

#include <fcntl.h>
#include <unistd.h>
#include <xxhash.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <new>
#include <nlohmann/json.hpp>
#include <vector>

#include "libdata/core/error.hpp"
#include "libdata/core/write_env.hpp"

namespace timclr {

fs::path partial_path(const fs::path& target) {
  return target.parent_path() / (target.filename().string() + ".partial-" + std::to_string(::getpid()));
}

void write_file_atomic(const fs::path& target, const std::string& contents) {
  if (target.has_parent_path()) fs::create_directories(target.parent_path());
  const fs::path temp = partial_path(target);
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail({target.string()}, "cannot create temporary file " + temp.string() + ": " + std::strerror(errno));
  std::size_t written = 0;
  while (written < contents.size()) {
    const ssize_t n = write_env().write(fd, contents.data() + written, contents.size() - written);
    if (n <= 0) {
      const int error = n < 0 ? errno : ENOSPC;
      ::close(fd);
      std::error_code ignored;
      fs::remove(temp, ignored);
      fail({target.string()}, std::string("write failed: ") + std::strerror(error) + " (disk full?)");
    }
    written += static_cast<std::size_t>(n);
  }
  ::close(fd);
  commit_file(temp, target);
}

void write_json_atomic(const fs::path& target, const nlohmann::json& value) {
  write_file_atomic(target, value.dump(2) + "\n");
}

namespace {

// A folder opens as a stream on Linux and then fails on the first read with libstdc++'s
// "basic_filebuf::underflow" message: say what it is instead.
void refuse_folder(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) fail({path.string()}, "is a folder, not a file");
}

}  // namespace

std::string read_file(const fs::path& path) {
  refuse_folder(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) fail({path.string()}, "cannot open file");
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::string read_file(const fs::path& path, std::uint64_t max_bytes, const std::string& what) {
  const auto too_big = [&](const std::string& size) {
    fail({path.string()}, "file is " + size + " bytes, more than " + what + " can be (" + std::to_string(max_bytes) +
                              "); refused unread");
  };
  refuse_folder(path);
  std::error_code ec;
  const std::uintmax_t size = fs::is_regular_file(path, ec) ? fs::file_size(path, ec) : 0;
  if (!ec && size > max_bytes) too_big(std::to_string(size));
  std::ifstream in(path, std::ios::binary);
  if (!in) fail({path.string()}, "cannot open file");
  std::string text;
  char buffer[1 << 16];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
    text.append(buffer, static_cast<std::size_t>(in.gcount()));
    if (text.size() > max_bytes) too_big("more than " + std::to_string(max_bytes));
  }
  return text;
}

namespace {

nlohmann::json parse_json(const fs::path& path, const std::string& text) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // Turn the byte offset into a line number so that the user can find the spot.
    const std::size_t offset = std::min<std::size_t>(e.byte, text.size());
    const long line = 1 + static_cast<long>(std::count(text.begin(), text.begin() + static_cast<long>(offset), '\n'));
    fail({path.string(), line}, std::string("invalid JSON: ") + e.what());
  } catch (const nlohmann::json::exception& e) {
    // A number past double's range ("2e308") is an out_of_range error of the parser, not a
    // parse_error (found by fuzzing: it escaped every reader of a JSON file).
    fail({path.string()}, std::string("invalid JSON: ") + e.what());
  }
}

}  // namespace

nlohmann::json read_json(const fs::path& path) { return parse_json(path, read_file(path)); }

nlohmann::json read_json(const fs::path& path, std::uint64_t max_bytes, const std::string& what) {
  return parse_json(path, read_file(path, max_bytes, what));
}

namespace {

std::string hex128(const XXH128_hash_t& h) {
  char hex[33];
  std::snprintf(hex, sizeof hex, "%016llx%016llx", static_cast<unsigned long long>(h.high64),
                static_cast<unsigned long long>(h.low64));
  return hex;
}

}  // namespace

ByteDigest::ByteDigest() : state_(XXH3_createState()) {
  if (!state_) throw std::bad_alloc();
  XXH3_128bits_reset(static_cast<XXH3_state_t*>(state_));
}

ByteDigest::~ByteDigest() { XXH3_freeState(static_cast<XXH3_state_t*>(state_)); }

void ByteDigest::update(const void* data, std::size_t bytes) {
  XXH3_128bits_update(static_cast<XXH3_state_t*>(state_), data, bytes);
}

std::string ByteDigest::hex() const { return hex128(XXH3_128bits_digest(static_cast<XXH3_state_t*>(state_))); }

std::pair<std::uint64_t, std::uint64_t> ByteDigest::words() const {
  const XXH128_hash_t h = XXH3_128bits_digest(static_cast<XXH3_state_t*>(state_));
  return {h.high64, h.low64};
}

std::string file_digest(const fs::path& path) {
  ByteDigest digest;
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) fail({path.string()}, "cannot open file for checksum");
  std::vector<char> buffer(1 << 20);
  std::size_t n;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), f)) > 0) digest.update(buffer.data(), n);
  std::fclose(f);
  return digest.hex();
}

std::string bytes_digest(const std::string& bytes) { return hex128(XXH3_128bits(bytes.data(), bytes.size())); }

bool stays_inside_root(const std::string& relative) {
  if (relative.empty()) return false;
  const fs::path p(relative);
  if (p.is_absolute() || p.has_root_name() || p.has_root_directory()) return false;
  int depth = 0;
  for (const auto& part : p.lexically_normal()) {
    const std::string s = part.string();
    if (s == "..") {
      if (--depth < 0) return false;
    } else if (s != "." && !s.empty()) {
      ++depth;
    }
  }
  return true;
}

}  // namespace timclr
