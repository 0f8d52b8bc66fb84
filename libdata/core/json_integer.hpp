#pragma once
// Integers out of untrusted JSON. nlohmann::json keeps a non-negative integer as uint64, a
// negative one as int64 and one past 64 bits as a double; get<long>() of the first wraps
// (2^64 - 1 becomes -1) and of the last is undefined behaviour. Every reader of an integer field
// asks integer_in first and words its own error.
#include <cstdint>
#include <limits>
#include <optional>

#include <nlohmann/json.hpp>

namespace timclr {

// `v` when it is a JSON integer in [lo, hi], checked before any conversion; nullopt when it is
// not an integer (a float, a number too large for 64 bits, another type) or out of range.
inline std::optional<std::int64_t> integer_in(const nlohmann::json& v,
                                              std::int64_t lo = std::numeric_limits<std::int64_t>::min(),
                                              std::int64_t hi = std::numeric_limits<std::int64_t>::max()) {
  if (!v.is_number_integer()) return std::nullopt;
  if (v.is_number_unsigned()) {
    const std::uint64_t u = v.get<std::uint64_t>();
    if (hi < 0 || u > static_cast<std::uint64_t>(hi) || (lo > 0 && u < static_cast<std::uint64_t>(lo)))
      return std::nullopt;
    return static_cast<std::int64_t>(u);
  }
  const std::int64_t s = v.get<std::int64_t>();
  if (s < lo || s > hi) return std::nullopt;
  return s;
}

}  // namespace timclr
