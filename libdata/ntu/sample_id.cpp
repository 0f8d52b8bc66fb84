#include "libdata/ntu/sample_id.hpp"

#include <cctype>
#include <cstdio>

namespace timclr::ntu {

SampleId SampleId::named(std::string name) {
  SampleId id;
  id.name = std::move(name);
  return id;
}

std::string SampleId::str() const {
  if (!name.empty()) return name;
  char buf[32];
  std::snprintf(buf, sizeof buf, "S%03dC%03dP%03dR%03dA%03d", setup, camera, performer, replication, action);
  return buf;
}

std::string SampleId::setup_camera() const {
  char buf[16];
  std::snprintf(buf, sizeof buf, "S%03dC%03d", setup, camera);
  return buf;
}

std::optional<SampleId> SampleId::parse(std::string_view text) {
  static constexpr char kLetters[] = {'S', 'C', 'P', 'R', 'A'};
  if (text.size() != 20) return std::nullopt;
  int values[5];
  for (int field = 0; field < 5; ++field) {
    const std::string_view part = text.substr(static_cast<std::size_t>(field) * 4, 4);
    if (part[0] != kLetters[field]) return std::nullopt;
    int v = 0;
    for (int i = 1; i < 4; ++i) {
      if (!std::isdigit(static_cast<unsigned char>(part[static_cast<std::size_t>(i)]))) return std::nullopt;
      v = v * 10 + (part[static_cast<std::size_t>(i)] - '0');
    }
    if (v == 0) return std::nullopt;
    values[field] = v;
  }
  return SampleId{values[0], values[1], values[2], values[3], values[4], {}};
}

}  // namespace timclr::ntu
