#include "libdata/core/write_env.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include "libdata/core/error.hpp"

namespace timclr {
namespace {

WriteEnv& posix() {
  static WriteEnv env;
  return env;
}

WriteEnv* current = nullptr;

}  // namespace

ssize_t WriteEnv::write(int fd, const void* data, std::size_t bytes) { return ::write(fd, data, bytes); }

int WriteEnv::fsync(int fd) { return ::fsync(fd); }

int WriteEnv::rename(const std::filesystem::path& from, const std::filesystem::path& to) {
  return std::rename(from.c_str(), to.c_str());
}

WriteEnv& write_env() { return current ? *current : posix(); }

WriteEnv* set_write_env(WriteEnv* env) {
  WriteEnv* previous = current;
  current = env;
  return previous;
}

void commit_file(const std::filesystem::path& from, const std::filesystem::path& to) {
  auto give_up = [&](const char* step, int error) {
    std::error_code ignored;
    std::filesystem::remove(from, ignored);
    fail({to.string()}, std::string(step) + " failed: " + std::strerror(error) + " (disk full?)");
  };
  const int fd = ::open(from.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) give_up("reopening the finished file", errno);
  // Durable before visible: a renamed file is trusted by resume after a power loss too.
  if (write_env().fsync(fd) != 0) {
    const int error = errno;
    ::close(fd);
    give_up("fsync", error);
  }
  ::close(fd);
  if (write_env().rename(from, to) != 0) give_up("rename", errno);
}

}  // namespace timclr
