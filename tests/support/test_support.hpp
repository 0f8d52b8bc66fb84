#pragma once
// Helpers for the test suites: scratch directories and running the timclr binary.
#include <filesystem>
#include <string>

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

// Runs a shell command line, capturing its output.
CommandResult run_command(const std::string& command_line);

// Runs the built `timclr` binary with `arguments` (already shell-quoted where needed).
CommandResult run_timclr(const std::string& arguments);

// Path of a video shipped by Debian's opencv-doc (vtest.avi, Megamind.avi, Megamind_bugy.avi), or
// empty when the package is not installed.
std::string opencv_doc_video(const std::string& name);

}  // namespace timclr::test
