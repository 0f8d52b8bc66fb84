#include "support/test_support.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <random>

#include "libdata/core/error.hpp"

namespace timclr::test {

ScratchDir::ScratchDir(const std::string& tag) {
  std::random_device rd;
  path_ = std::filesystem::temp_directory_path() /
          ("timclr-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
  std::filesystem::create_directories(path_);
}

ScratchDir::~ScratchDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

std::string data_error_of(const std::function<void()>& body) {
  try {
    body();
  } catch (const DataError& e) {
    return e.what();
  }
  return {};
}

::testing::AssertionResult exits_saying(const CommandResult& r, int status, const std::vector<std::string>& texts) {
  if (r.status != status)
    return ::testing::AssertionFailure() << "exit status " << r.status << ", not " << status << "; output:\n"
                                         << r.output;
  for (const auto& t : texts)
    if (r.output.find(t) == std::string::npos)
      return ::testing::AssertionFailure() << "no '" << t << "' in the output:\n" << r.output;
  return ::testing::AssertionSuccess();
}

CommandResult run_command(const std::string& command_line) {
  CommandResult result;
  const std::string full = command_line + " 2>&1";
  FILE* pipe = ::popen(full.c_str(), "r");
  if (!pipe) return result;
  std::array<char, 4096> buffer{};
  std::size_t n;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) result.output.append(buffer.data(), n);
  const int raw = ::pclose(pipe);
  result.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return result;
}

CommandResult run_timclr(const std::string& arguments) {
  return run_command(std::string(TIMCLR_BINARY) + " " + arguments);
}

std::string opencv_doc_video(const std::string& name) {
  const std::filesystem::path p = std::filesystem::path("/usr/share/doc/opencv-doc/examples/data") / name;
  return std::filesystem::exists(p) ? p.string() : std::string();
}

}  // namespace timclr::test
