#include "libdata/core/error.hpp"

namespace timclr {

std::string located(const Where& where, const std::string& message) {
  std::string out;
  if (!where.file.empty()) {
    out += where.file;
    if (where.line >= 0) out += ":" + std::to_string(where.line);
    out += ": ";
  }
  if (where.frame >= 0) out += "frame " + std::to_string(where.frame) + ": ";
  if (!where.sample.empty()) out += "sample " + where.sample + ": ";
  return out + message;
}

void fail(const Where& where, const std::string& message) { throw DataError(located(where, message)); }

void fail(const std::string& message) { throw DataError(message); }

}  // namespace timclr
