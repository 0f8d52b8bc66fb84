// The random streams are part of the stored formats: pair plans, augmented views, splits and
// fixtures are pure functions of them. These values were produced by the streams as they stood
// before they were composed from core/random.hpp's one mixer; a change to any composition fails.
#include <gtest/gtest.h>

#include "libdata/augment/counter_rng.hpp"
#include "libdata/core/random.hpp"

namespace {

TEST(Random, SplitMix64MatchesTheReferenceSequence) {
  // Seed 0 gives SplitMix64's published first outputs.
  timclr::SplitMix64 s(0);
  EXPECT_EQ(s.next(), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(s.next(), 0x6e789e6aa1b965f4ULL);
  EXPECT_EQ(s.next(), 0x06c45d188009454fULL);
}

TEST(Random, ViewStreamKeepsItsComposition) {
  timclr::augment::CounterRng c({7, 1, 42, 1});
  EXPECT_EQ(c.next(), 0xac65199da032ccc6ULL);
  EXPECT_EQ(c.next(), 0x3e32f7f87f0cf4e2ULL);
  EXPECT_EQ(c.next(), 0x1f6a30bed511ab98ULL);
}

TEST(Random, KeyedStreamKeepsItsComposition) {
  timclr::KeyedRandom k(timclr::hash_keys(7, 0x5e7c, 3, 2));
  EXPECT_EQ(k.next(), 0xa898c4f74c08d4b7ULL);
  EXPECT_EQ(k.next(), 0x9e77821f053df221ULL);
  EXPECT_EQ(k.next(), 0x5554af79fc97813cULL);
}

TEST(Random, PlanStreamIsSplitMix64FromAChainedKey) {
  // pairs/pair_plan.cpp's per-sample stream: key = f(seed ^ f(id hash ^ f(purpose))), then the
  // SplitMix64 sequence from that key (f = mix64_finalise).
  using timclr::mix64_finalise;
  timclr::SplitMix64 s(mix64_finalise(7 ^ mix64_finalise(0x1234 ^ mix64_finalise(2))));
  EXPECT_EQ(s.next(), 0x8f1a45e7d28ea92aULL);
  EXPECT_EQ(s.next(), 0x6b4ace7997dd5b66ULL);
  EXPECT_EQ(s.next(), 0xc47919bd772a9c5aULL);
}

TEST(Random, OneFamilyWithItsTwoIntegerRulesNamed) {
  // The same 64-bit words give each rule's integer: modulo is next() % n, scaled is
  // floor(uniform() * n); the uniforms of all three generators use the same 53 bits.
  for (const std::uint64_t n : {1ULL, 7ULL, 1000ULL, 1ULL << 40}) {
    timclr::KeyedRandom a(42), b(42);
    EXPECT_EQ(a.modulo(n), b.next() % n);
    timclr::augment::CounterRng c({3, 1, 4, 1}), d({3, 1, 4, 1});
    EXPECT_EQ(c.scaled(n), static_cast<std::uint64_t>(d.uniform() * static_cast<double>(n)));
    timclr::SplitMix64 e(9), f(9);
    EXPECT_EQ(e.uniform(), static_cast<double>(f.next() >> 11) * 0x1.0p-53);
  }
  timclr::KeyedRandom r(1);
  EXPECT_EQ(r.modulo(0), 0u);
  EXPECT_EQ(r.scaled(0), 0u);
  for (int i = 0; i < 1000; ++i) {
    const int v = r.between(-3, 3);
    EXPECT_TRUE(v >= -3 && v <= 3) << v;
  }
}

}  // namespace
