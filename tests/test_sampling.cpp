// Sample patterns: stratification of Owen-scrambled Sobol points, determinism, independence of seeds.
#include "phongrt/sampling.h"

#include <gtest/gtest.h>

#include <algorithm>

#include <set>
#include <vector>

namespace phongrt {
namespace {

TEST(Sampling, PowerOfTwoPrefixesAreStratifiedInEveryElementaryInterval) {
  // A (0, 2)-sequence: the first 2^k points put exactly one point in every dyadic box of area 2^−k.
  for (uint32_t seed : {0u, 7u, 123456u}) {
    for (int k : {2, 4, 6}) {
      const uint32_t n = 1u << k;
      for (int split = 0; split <= k; ++split) {
        const uint32_t nx = 1u << split, ny = n / nx;
        std::set<uint32_t> cells;
        for (uint32_t i = 0; i < n; ++i) {
          const Vec2 p = sobol_owen_2d(i, seed);
          ASSERT_GE(p.x, 0.0f);
          ASSERT_LT(p.x, 1.0f);
          ASSERT_GE(p.y, 0.0f);
          ASSERT_LT(p.y, 1.0f);
          cells.insert(static_cast<uint32_t>(p.x * nx) * ny + static_cast<uint32_t>(p.y * ny));
        }
        EXPECT_EQ(cells.size(), n) << "seed " << seed << " n " << n << " boxes " << nx << "x" << ny;
      }
    }
  }
}

TEST(Sampling, PatternsAreDeterministicAndSeedsDecorrelate) {
  EXPECT_EQ(sobol_owen_2d(5, 99), sobol_owen_2d(5, 99));
  EXPECT_NE(sobol_owen_2d(5, 99), sobol_owen_2d(5, 100));
  EXPECT_NE(pattern_seed(3, 4, SampleDimension::pixel, 0, 0), pattern_seed(3, 4, SampleDimension::shadow, 0, 0));
  EXPECT_NE(pattern_seed(3, 4, SampleDimension::shadow, 0, 0), pattern_seed(4, 3, SampleDimension::shadow, 0, 0));
  // Mean of many points is near the centre (no bias towards a corner).
  Vec2 sum(0.0f);
  for (uint32_t i = 0; i < 4096; ++i) sum += sobol_owen_2d(i, 42);
  EXPECT_NEAR(sum.x / 4096.0f, 0.5f, 1e-3f);
  EXPECT_NEAR(sum.y / 4096.0f, 0.5f, 1e-3f);
}

// Burley's construction written out as the paper has it, loops and all: the reference the library's shortened form
// (four bit reversals, the second dimension as a superset sum) must match bit for bit.
uint32_t reference_reverse(uint32_t x) {
  uint32_t r = 0;
  for (int b = 0; b < 32; ++b) r |= ((x >> b) & 1u) << (31 - b);
  return r;
}

uint32_t reference_scramble(uint32_t x, uint32_t seed) {  // nested uniform scramble: reverse, Laine-Karras, reverse
  x = reference_reverse(x) + seed;
  x ^= x * 0x6c50b47cu;
  x ^= x * 0xb82f1e52u;
  x ^= x * 0xc7afe638u;
  x ^= x * 0x8d22f6e6u;
  return reference_reverse(x);
}

Vec2 reference_sobol_owen_2d(uint32_t index, uint32_t seed) {
  const uint32_t shuffled = reference_scramble(index, mix_bits(seed ^ 0xa511e9b3u));
  const uint32_t d0 = reference_reverse(shuffled);  // van der Corput
  uint32_t d1 = 0;  // direction numbers v_0 = 2^31, v_k = v_(k-1) ^ (v_(k-1) >> 1)
  uint32_t v = 1u << 31;
  for (uint32_t i = shuffled; i != 0; i >>= 1, v ^= v >> 1) {
    if (i & 1u) d1 ^= v;
  }
  return {bits_to_unit_float(reference_scramble(d0, mix_bits(seed ^ 0x63d83595u))),
          bits_to_unit_float(reference_scramble(d1, mix_bits(seed ^ 0x2f1c4e7du)))};
}

TEST(Sampling, PointsAreBurleysConstructionBitForBit) {
  uint32_t state = 1;
  const auto next = [&state] { return state = state * 1664525u + 1013904223u; };
  for (uint32_t seed : {0u, 1u, 0xffffffffu}) {
    for (uint32_t i = 0; i < 5000; ++i) ASSERT_EQ(sobol_owen_2d(i, seed), reference_sobol_owen_2d(i, seed)) << i;
  }
  for (int k = 0; k < 20000; ++k) {
    const uint32_t i = next(), seed = next();
    ASSERT_EQ(sobol_owen_2d(i, seed), reference_sobol_owen_2d(i, seed)) << i << " " << seed;
  }
}

TEST(Sampling, LanesGiveTheScalarPoints) {
  // Every lane count, including more lanes than a packet has and counts that leave a vector remainder.
  uint32_t state = 7;
  const auto next = [&state] { return state = state * 1664525u + 1013904223u; };
  for (const int lanes : {1, 3, 8, 15, 16, 17, 40}) {
    std::vector<uint32_t> index(lanes), seed(lanes);
    std::vector<float> u(lanes + 1, -1.0f), v(lanes + 1, -1.0f);
    for (int i = 0; i < lanes; ++i) index[i] = i % 2 ? next() : static_cast<uint32_t>(i), seed[i] = next();
    sobol_owen_2d_lanes(lanes, index.data(), seed.data(), u.data(), v.data());
    for (int i = 0; i < lanes; ++i) {
      EXPECT_EQ(Vec2(u[i], v[i]), sobol_owen_2d(index[i], seed[i])) << lanes << " lanes, lane " << i;
    }
    EXPECT_EQ(u[lanes], -1.0f);  // nothing written past the lanes
    EXPECT_EQ(v[lanes], -1.0f);
  }
}

TEST(Sampling, KeysDerivedOnceGiveTheScalarPointsAtEveryIndex) {
  // A pattern's keys derived once and drawn at several indices, as a pixel's samples and an area light's shadow
  // samples draw them: each point is the reference's.
  uint32_t state = 11;
  const auto next = [&state] { return state = state * 1664525u + 1013904223u; };
  for (const int lanes : {1, 5, 16}) {
    uint32_t seed[kMaxLanes];
    for (int i = 0; i < lanes; ++i) seed[i] = next();
    SobolKeyLanes keys;
    sobol_owen_keys_lanes(lanes, seed, keys);
    for (uint32_t draw = 0; draw < 6; ++draw) {
      uint32_t index[kMaxLanes];
      float u[kMaxLanes + 1], v[kMaxLanes + 1];
      std::fill(u, u + kMaxLanes + 1, -1.0f), std::fill(v, v + kMaxLanes + 1, -1.0f);
      for (int i = 0; i < lanes; ++i) index[i] = draw < 4 ? draw : next();  // the same sample on every lane, then any
      sobol_owen_2d_lanes(lanes, index, keys, u, v);
      for (int i = 0; i < lanes; ++i) {
        EXPECT_EQ(Vec2(u[i], v[i]), reference_sobol_owen_2d(index[i], seed[i])) << lanes << " lanes, draw " << draw;
      }
      EXPECT_EQ(u[lanes], -1.0f);  // nothing written past the lanes
      EXPECT_EQ(v[lanes], -1.0f);
    }
  }
}

}  // namespace
}  // namespace phongrt
