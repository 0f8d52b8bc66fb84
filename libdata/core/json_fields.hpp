#pragma once
// Fields out of untrusted JSON, read without nlohmann's exceptions escaping.
//
// Integers: nlohmann::json keeps a non-negative integer as uint64, a negative one as int64 and one
// past 64 bits as a double; get<long>() of the first wraps (2^64 - 1 becomes -1) and of the last is
// undefined behaviour. Every reader of an integer field asks integer_in first and words its own error.
//
// Strings: j.value("format", "") throws nlohmann's type_error when the key is there with another
// type ({"format": []}, fuzzing findings 14 and 15). A reader tests a format or kind tag with tag_is
// and reads an optional string with text_or, which fails with a DataError naming the file and field.
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "libdata/core/error.hpp"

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

// True when `j` is an object whose `key` is the string `value`; false for any other shape. Never throws.
inline bool tag_is(const nlohmann::json& j, const char* key, std::string_view value) {
  if (!j.is_object()) return false;
  const auto it = j.find(key);
  return it != j.end() && it->is_string() && it->get_ref<const std::string&>() == value;
}

// `j[key]` when it is a string, `fallback` when `j` is not an object or has no `key`; a `key` of
// another type fails as "<file>: <field>.<key>: expected a string" (`field` may be empty).
inline std::string text_or(const nlohmann::json& j, const char* key, const std::string& fallback,
                           const std::string& file, const std::string& field = {}) {
  if (!j.is_object()) return fallback;
  const auto it = j.find(key);
  if (it == j.end()) return fallback;
  if (!it->is_string())
    throw DataError(file + ": " + (field.empty() ? key : field + "." + key) + ": expected a string");
  return it->get<std::string>();
}

}  // namespace timclr
