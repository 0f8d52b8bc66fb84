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

// The generator family: every generator of the project (KeyedRandom and SplitMix64 here,
// augment::CounterRng for the views) derives from Draws, which turns its 64-bit words
// (Gen::next()) into draws. The two integer rules are named, never one `below` that means one
// or the other: each stream's rule is fixed by what it already produced (stored plans, splits,
// fixtures, views), so both stay.
//   modulo(n)  next() % n: the plans', splits' and fixtures' rule; bias below n / 2^64
//   scaled(n)  floor(uniform() * n): the views' and shuffles' rule; bias below 2^-20 for n < 2^32
template <class Gen>
class Draws {
 public:
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(gen().next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  bool bernoulli(double p) { return uniform() < p; }
  // Uniform integers in [0, n); 0 for n = 0.
  std::uint64_t modulo(std::uint64_t n) { return n ? gen().next() % n : 0; }
  std::uint64_t scaled(std::uint64_t n) {
    if (n == 0) return 0;
    const auto k = static_cast<std::uint64_t>(uniform() * static_cast<double>(n));
    return k < n ? k : n - 1;  // rounding of the product can reach n for very large n
  }
  // Uniform integer in [lo, hi] (hi >= lo), by the modulo rule.
  int between(int lo, int hi) { return lo + static_cast<int>(modulo(static_cast<std::uint64_t>(hi - lo + 1))); }

 private:
  Gen& gen() { return static_cast<Gen&>(*this); }
};

// A small deterministic stream seeded from keys: draw n (n = 0, 1, ...) is mix64(key + n).
class KeyedRandom : public Draws<KeyedRandom> {
 public:
  explicit KeyedRandom(std::uint64_t key) : state_(key) {}
  std::uint64_t next() { return mix64(state_++); }

 private:
  std::uint64_t state_;
};

// The reference SplitMix64 sequence: draw n (n = 1, 2, ...) is mix64_finalise(seed + n * gamma).
// Its stream is the same on every platform and standard library, unlike
// std::uniform_*_distribution: fixtures, splits and pair plans must not depend on libstdc++.
class SplitMix64 : public Draws<SplitMix64> {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() { return mix64_finalise(state_ += kGoldenGamma); }

 private:
  std::uint64_t state_;
};

}  // namespace timclr
