#include "tests/fuzz/fuzz_support.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>

namespace timclr::fuzz {

namespace fs = std::filesystem;

namespace {

const fs::path& folder() {
  static const fs::path dir = [] {
    std::error_code ec;
    const fs::path base = fs::is_directory("/dev/shm", ec) ? fs::path("/dev/shm") : fs::temp_directory_path();
    return base / ("timclr-fuzz-" + std::to_string(getpid()));
  }();
  return dir;
}

void remove_folder() {
  std::error_code ec;
  fs::remove_all(folder(), ec);
}

}  // namespace

const fs::path& fresh_scratch() {
  static const bool registered = std::atexit(remove_folder) == 0;
  (void)registered;
  remove_folder();
  fs::create_directories(folder());
  return folder();
}

fs::path put(const std::string& relative, const std::string& bytes) {
  const fs::path path = folder() / relative;
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

void said(const char* message) {
  static const bool verbose = std::getenv("TIMCLR_FUZZ_VERBOSE") != nullptr;
  if (verbose) std::fprintf(stderr, "refused: %s\n", message);
}

std::vector<std::string> parts(const std::string& input, std::size_t count) {
  static const std::string marker = "\n#--split--#\n";
  std::vector<std::string> out;
  std::size_t at = 0;
  while (out.size() + 1 < count) {
    const auto next = input.find(marker, at);
    if (next == std::string::npos) break;
    out.push_back(input.substr(at, next - at));
    at = next + marker.size();
  }
  out.push_back(at <= input.size() ? input.substr(at) : std::string());
  out.resize(count);
  return out;
}

}  // namespace timclr::fuzz
