#pragma once
// Errors that cross module borders. Every message says what went wrong, where (file, line or
// frame, sample id) and, where it helps, what to do about it.
#include <stdexcept>
#include <string>
#include <utility>

namespace timclr {

// Bad input or a user mistake: reported to the user, never a bug in timclr.
class DataError : public std::runtime_error {
 public:
  explicit DataError(const std::string& message) : std::runtime_error(message) {}
};

// A DataError located in a file, optionally at a line (1-based) or a frame index (0-based).
struct Where {
  Where() = default;
  Where(std::string file_, long line_ = -1, long frame_ = -1, std::string sample_ = {})  // NOLINT
      : file(std::move(file_)), line(line_), frame(frame_), sample(std::move(sample_)) {}
  static Where in_sample(std::string sample_id, long frame_ = -1) {
    return Where({}, -1, frame_, std::move(sample_id));
  }

  std::string file;
  long line = -1;
  long frame = -1;
  std::string sample;
};

// "file:line: frame N: sample S: message" with the parts that are known.
std::string located(const Where& where, const std::string& message);

[[noreturn]] void fail(const Where& where, const std::string& message);
[[noreturn]] void fail(const std::string& message);

}  // namespace timclr
