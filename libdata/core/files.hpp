#pragma once
// File helpers shared by every writer: nothing is ever written half. Outputs go to a temporary
// name beside the target and are renamed over it once complete.
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>

#include <nlohmann/json_fwd.hpp>

namespace timclr {

namespace fs = std::filesystem;

// The temporary name used while `target` is being written ("<target>.partial-<pid>").
fs::path partial_path(const fs::path& target);

// Writes `contents` to `target` atomically (temporary file, fsync, rename). Creates parent dirs.
void write_file_atomic(const fs::path& target, const std::string& contents);

// Pretty-printed JSON (2-space indent, trailing newline), written atomically.
void write_json_atomic(const fs::path& target, const nlohmann::json& value);

// Reads and parses a JSON file; a DataError names the file and the parser's position on failure.
nlohmann::json read_json(const fs::path& path);
// Same, read with read_file(path, max_bytes, what).
nlohmann::json read_json(const fs::path& path, std::uint64_t max_bytes, const std::string& what);

// Reads a whole file; DataError if it cannot be opened.
std::string read_file(const fs::path& path);

// Same, for a file timclr did not write: DataError naming the file when it holds more than
// `max_bytes` (checked from its size before reading, and again while reading, so that a sparse
// or growing file, or a device such as /dev/zero, never costs more than `max_bytes` of memory).
// `what` names the kind of file in the message ("a .skeleton file").
std::string read_file(const fs::path& path, std::uint64_t max_bytes, const std::string& what);

// XXH3-128 digest of a file's bytes, as 32 lowercase hex digits ("xxh128:" is not prepended).
std::string file_digest(const fs::path& path);

// XXH3-128 digest of bytes in memory, same format as file_digest.
std::string bytes_digest(const std::string& bytes);

// The same digest over bytes that arrive in pieces (the digest of their concatenation), without
// holding them together: file_digest reads through one, and liblearn hashes model weights
// tensor by tensor with one.
class ByteDigest {
 public:
  ByteDigest();
  ~ByteDigest();
  ByteDigest(const ByteDigest&) = delete;
  ByteDigest& operator=(const ByteDigest&) = delete;
  void update(const void* data, std::size_t bytes);
  std::string hex() const;                                // 32 lowercase hex digits, as file_digest
  std::pair<std::uint64_t, std::uint64_t> words() const;  // {high, low} 64-bit halves

 private:
  void* state_;  // XXH3_state_t, kept out of this header
};

// True when `relative` stays inside its root: not absolute, no ".." that escapes, not empty.
bool stays_inside_root(const std::string& relative);

}  // namespace timclr
