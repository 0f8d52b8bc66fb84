#include "libdata/core/directory_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include "libdata/core/error.hpp"

namespace timclr {
namespace {

std::string host_name() {
  char name[256] = {};
  if (::gethostname(name, sizeof name - 1) != 0) return "unknown host";
  return name;
}

// What the holder wrote into the lock file, trimmed to one short printable line.
std::string holder_of(int fd) {
  char text[256] = {};
  const ssize_t n = ::pread(fd, text, sizeof text - 1, 0);
  std::string out;
  for (ssize_t i = 0; i < n; ++i) {
    const char c = text[i];
    if (c == '\n') break;
    out += (c >= 32 && c < 127) ? c : '?';
  }
  return out.empty() ? "another process (it has not yet written its PID)" : out;
}

bool same_file(int fd, const std::filesystem::path& path) {
  struct stat by_fd {
  }, by_path{};
  if (::fstat(fd, &by_fd) != 0 || ::stat(path.c_str(), &by_path) != 0) return false;
  return by_fd.st_dev == by_path.st_dev && by_fd.st_ino == by_path.st_ino;
}

}  // namespace

DirectoryLock::DirectoryLock(const std::filesystem::path& dir, const std::string& purpose) {
  std::filesystem::create_directories(dir);
  path_ = dir / kFileName;
  // A holder removes the file on release; whoever locked the removed inode retries.
  for (int attempt = 0; attempt < 100; ++attempt) {
    const int fd = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) fail({dir.string()}, std::string("cannot create the lock file: ") + std::strerror(errno));
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int error = errno;
      const std::string holder = holder_of(fd);
      ::close(fd);
      if (error == EWOULDBLOCK)
        fail({dir.string()}, "is in use by another writer: held by " + holder +
                                 "; wait for it to finish, or choose another output directory");
      fail({dir.string()}, std::string("cannot lock ") + kFileName + ": " + std::strerror(error));
    }
    if (!same_file(fd, path_)) {
      ::close(fd);
      continue;
    }
    const std::time_t now = std::time(nullptr);
    char since[32] = {};
    std::strftime(since, sizeof since, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
    const std::string text =
        "PID " + std::to_string(::getpid()) + " on host " + host_name() + " (" + purpose + ") since " + since + "\n";
    if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, text.data(), text.size(), 0) != static_cast<ssize_t>(text.size())) {
      ::close(fd);
      fail({path_.string()}, "cannot write the lock file (disk full?)");
    }
    fd_ = fd;
    return;
  }
  fail({dir.string()}, "cannot lock: the lock file keeps being replaced");
}

DirectoryLock::~DirectoryLock() {
  if (fd_ < 0) return;
  ::unlink(path_.c_str());
  ::close(fd_);
}

bool is_lock_file(const std::filesystem::path& path) { return path.filename() == DirectoryLock::kFileName; }

}  // namespace timclr
