#pragma once
// One writer per directory. A DirectoryLock holds an exclusive flock(2) on "<dir>/.timclr.lock"
// for as long as it lives; the file records the holder's PID, host and purpose so that a second
// writer fails at once with a message naming them. Used by `pairs build`, `pairs merge` and
// `labels shards` on their output directory, and meant for a training run's directory too.
//
// Caveat: flock is honoured on local file systems, and on NFS (v4, or v3 with lockd) and Lustre
// (mounted with -o flock) through their lock daemons. On a network file system mounted without
// lock support flock may succeed in both writers: the lock then protects nothing.
#include <filesystem>
#include <string>

namespace timclr {

class DirectoryLock {
 public:
  // Name of the lock file inside the locked directory; writers that clear a directory skip it.
  static constexpr const char* kFileName = ".timclr.lock";

  // Creates `dir` if needed and locks it without waiting. DataError naming the directory and the
  // holder ("held by PID 1234 on host h (pairs build) since ...") when another process holds it.
  DirectoryLock(const std::filesystem::path& dir, const std::string& purpose);
  // Releases the lock and removes the lock file (safe: a waiter that opened the removed file
  // notices it is stale and retries on a fresh one).
  ~DirectoryLock();
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;

  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
};

// True for the lock file's name (so that directory scans can ignore it).
bool is_lock_file(const std::filesystem::path& path);

}  // namespace timclr
