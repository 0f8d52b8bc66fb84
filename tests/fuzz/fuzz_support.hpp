#pragma once
// What every fuzz target shares (tests/fuzz/README.md): a scratch folder in memory for the input
// as a file, inputs of several files, and the rule that a DataError is a normal outcome.
//
// A target calls the entry point the CLI calls on the bytes. A DataError is how timclr refuses
// bad input: it returns. Anything else escapes to libFuzzer and is a finding: another exception
// (a JSON type error, std::out_of_range: a user would read an unclear message), a crash, a
// sanitizer report, a leak, a timeout, or memory over the target's -rss_limit_mb.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "libdata/core/error.hpp"

namespace timclr::fuzz {

// A folder of this process under /dev/shm (or the temp folder), emptied: call it once per input.
// Removed when the process exits.
const std::filesystem::path& fresh_scratch();

// Writes `bytes` to the scratch folder / relative (folders made) and returns the path.
std::filesystem::path put(const std::string& relative, const std::string& bytes);

// The input as text.
inline std::string text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// An input that stands for several files: its parts between lines "#--split--#" (the
// dictionaries name the marker, so that the fuzzer keeps and moves it). Missing parts are empty.
std::vector<std::string> parts(const std::string& input, std::size_t count);

// Writes `message` to stderr when TIMCLR_FUZZ_VERBOSE is set.
void said(const char* message);

// Runs `body`; a DataError (timclr's refusal of bad input) is swallowed, anything else escapes.
// With TIMCLR_FUZZ_VERBOSE set, the refusal's message goes to stderr (replaying one input).
template <class Body>
void refuses_or_reads(Body&& body) {
  try {
    body();
  } catch (const DataError& e) {
    said(e.what());
  }
}

}  // namespace timclr::fuzz
