#pragma once
// Helpers for the test suites: scratch directories, running the timclr binary, and a write
// environment that fails on purpose.
#include <cerrno>

#include <atomic>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "libdata/core/write_env.hpp"

namespace timclr::test {

// A fresh directory under the system temp dir, removed when the object dies.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& tag);
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

struct CommandResult {
  int status = -1;
  std::string output;  // stdout and stderr together
};

// The message of the DataError `body` throws, or empty when it throws none (another exception
// escapes: a test that expects a DataError must not pass on a programming bug).
std::string data_error_of(const std::function<void()>& body);

// Runs a shell command line, capturing its output.
CommandResult run_command(const std::string& command_line);

// Success when `r` exited with `status` and its output holds each of `texts`; a failure shows
// what was missing and the whole output.
::testing::AssertionResult exits_saying(const CommandResult& r, int status, const std::vector<std::string>& texts);

// Runs the built `timclr` binary with `arguments` (already shell-quoted where needed).
CommandResult run_timclr(const std::string& arguments);

// Path of a video shipped by Debian's opencv-doc (vtest.avi, Megamind.avi, Megamind_bugy.avi), or
// empty when the package is not installed.
std::string opencv_doc_video(const std::string& name);

// Replaces the write environment for its lifetime and fails its `fail_at`-th call (write, fsync
// or rename, counted together from 1) with ENOSPC (odd k) or EIO (even k); 0 never fails, which
// counts the calls a job makes.
class FailingEnv : public WriteEnv {
 public:
  explicit FailingEnv(long fail_at) : fail_at_(fail_at), previous_(set_write_env(this)) {}
  ~FailingEnv() override { set_write_env(previous_); }
  ssize_t write(int fd, const void* data, std::size_t bytes) override {
    return hit() ? -1 : WriteEnv::write(fd, data, bytes);
  }
  int fsync(int fd) override { return hit() ? -1 : WriteEnv::fsync(fd); }
  int rename(const std::filesystem::path& from, const std::filesystem::path& to) override {
    return hit() ? -1 : WriteEnv::rename(from, to);
  }
  long calls() const { return calls_; }

 private:
  bool hit() {
    if (++calls_ != fail_at_) return false;
    errno = fail_at_ % 2 ? ENOSPC : EIO;
    return true;
  }
  long fail_at_;
  std::atomic<long> calls_{0};
  WriteEnv* previous_;
};

}  // namespace timclr::test
