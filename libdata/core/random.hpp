#pragma once
// Counter-based randomness: every draw is a pure function of its keys, so results do not depend
// on thread count, scheduling or which other items exist. This is the project's one 64-bit
// mixer; every stream (view draws, pair plans, splits, fixtures) is composed from it, and each
// composition is fixed: changing one changes stored plans, views and shards.
#include <cstdint>
#include <string_view>

namespace timclr {

// SplitMix64's increment, the odd 64-bit golden-ratio constant (Steele, Lea, Flood 2014).
inline constexpr std::uint64_t kGoldenGamma = 0x9e3779b97f4a7c15ULL;

// SplitMix64's output function: a bijective 64-bit mix with full avalanche.
constexpr std::uint64_t mix64_finalise(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// One SplitMix64 step from x: the finaliser of x + gamma.
constexpr std::uint64_t mix64(std::uint64_t x) { return mix64_finalise(x + kGoldenGamma); }

constexpr std::uint64_t hash_keys(std::uint64_t a) { return mix64(a); }
template <typename... Rest>
constexpr std::uint64_t hash_keys(std::uint64_t a, std::uint64_t b, Rest... rest) {
  return hash_keys(mix64(a) ^ (b + 0x632be59bd9b4e019ULL), static_cast<std::uint64_t>(rest)...);
}

// FNV-1a of a string, for keying draws by names such as sample ids.
constexpr std::uint64_t hash_string(std::string_view s) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (char c : s) h = (h ^ static_cast<unsigned char>(c)) * 0x100000001b3ULL;
  return h;
}

// A small deterministic stream seeded from keys: draw n (n = 0, 1, ...) is mix64(key + n).
class KeyedRandom {
 public:
  explicit KeyedRandom(std::uint64_t key) : state_(key) {}
  std::uint64_t next() { return mix64(state_++); }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [0, n).
  std::uint64_t below(std::uint64_t n) { return n ? next() % n : 0; }

 private:
  std::uint64_t state_;
};

// The reference SplitMix64 sequence: draw n (n = 1, 2, ...) is mix64_finalise(seed + n * gamma).
// Its stream is the same on every platform and standard library, unlike
// std::uniform_*_distribution: fixtures, splits and pair plans must not depend on libstdc++.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() { return mix64_finalise(state_ += kGoldenGamma); }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  // Uniform integer in [lo, hi] (hi >= lo).
  int between(int lo, int hi) { return lo + static_cast<int>(next() % static_cast<std::uint64_t>(hi - lo + 1)); }

 private:
  std::uint64_t state_;
};

}  // namespace timclr
