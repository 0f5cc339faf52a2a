// sampling.cpp — Owen-scrambled Sobol points (Burley 2020).
#include "phongrt/sampling.h"

#include "isa_target.h"

#include <algorithm>

namespace phongrt {
namespace {

[[gnu::always_inline]] inline uint32_t reverse_bits(uint32_t x) {
  x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
  x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
  x = ((x >> 4) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4);
  x = ((x >> 8) & 0x00ff00ffu) | ((x & 0x00ff00ffu) << 8);
  return (x >> 16) | (x << 16);
}

// A hash in which each bit depends only on the bits below it (Laine & Karras 2011, with Burley's
// constants): applied to bit-reversed values it permutes every dyadic interval as Owen scrambling does.
[[gnu::always_inline]] inline uint32_t laine_karras_permutation(uint32_t x, uint32_t seed) {
  x += seed;
  x ^= x * 0x6c50b47cu;
  x ^= x * 0xb82f1e52u;
  x ^= x * 0xc7afe638u;
  x ^= x * 0x8d22f6e6u;
  return x;
}

// The second Sobol dimension, bit-reversed: its direction numbers v_k = v_(k-1) ^ (v_(k-1) >> 1), v_0 = 2^31, make
// its generator matrix Pascal's triangle mod 2. By Lucas' theorem bit 31 - j of v_k is set exactly where j's bits are
// a subset of k's, so bit j of the reversed point is the XOR of the index's bits k ⊇ j: a superset sum over the
// five bits of j, one masked shift each.
[[gnu::always_inline]] inline uint32_t sobol_second_reversed(uint32_t index) {
  index ^= (index >> 1) & 0x55555555u;
  index ^= (index >> 2) & 0x33333333u;
  index ^= (index >> 4) & 0x0f0f0f0fu;
  index ^= (index >> 8) & 0x00ff00ffu;
  index ^= (index >> 16) & 0x0000ffffu;
  return index;
}

// The scramble keys of a seed: the index shuffle's, then each dimension's.
[[gnu::always_inline]] inline uint32_t shuffle_key(uint32_t seed) { return mix_bits(seed ^ 0xa511e9b3u); }
[[gnu::always_inline]] inline uint32_t first_key(uint32_t seed) { return mix_bits(seed ^ 0x63d83595u); }
[[gnu::always_inline]] inline uint32_t second_key(uint32_t seed) { return mix_bits(seed ^ 0x2f1c4e7du); }

// sobol_owen_2d() as fixed-point pairs, from its seed's keys. The index is shuffled by a nested uniform scramble
// (reverse, permute, reverse), then both dimensions are scrambled the same way. The first dimension is the shuffled
// index bit-reversed (van der Corput), so its scramble starts from the shuffled index itself; the second starts from
// sobol_second_reversed(): four bit reversals in all, no loop over the index's bits.
[[gnu::always_inline]] inline void sobol_owen_bits(uint32_t index, uint32_t shuffle, uint32_t first, uint32_t second,
                                                   uint32_t& d0, uint32_t& d1) {
  const uint32_t shuffled = reverse_bits(laine_karras_permutation(reverse_bits(index), shuffle));
  d0 = reverse_bits(laine_karras_permutation(shuffled, first));
  d1 = reverse_bits(laine_karras_permutation(sobol_second_reversed(shuffled), second));
}

// The lane loops in the form the compiler gives them for the target they are compiled for.
[[gnu::always_inline]] inline void key_lanes(int lanes, const uint32_t* seed, SobolKeyLanes& keys) {
#pragma omp simd
  for (int i = 0; i < lanes; ++i) {
    keys.shuffle[i] = shuffle_key(seed[i]);
    keys.first[i] = first_key(seed[i]);
    keys.second[i] = second_key(seed[i]);
  }
}

[[gnu::always_inline]] inline void sobol_lanes(int lanes, const uint32_t* index, const SobolKeyLanes& keys, float* u,
                                               float* v) {
#pragma omp simd
  for (int i = 0; i < lanes; ++i) {
    uint32_t d0, d1;
    sobol_owen_bits(index[i], keys.shuffle[i], keys.first[i], keys.second[i], d0, d1);
    u[i] = bits_to_unit_float(d0);
    v[i] = bits_to_unit_float(d1);
  }
}

void key_lanes_baseline(int lanes, const uint32_t* seed, SobolKeyLanes& keys) { key_lanes(lanes, seed, keys); }

void sobol_lanes_baseline(int lanes, const uint32_t* index, const SobolKeyLanes& keys, float* u, float* v) {
  sobol_lanes(lanes, index, keys, u, v);
}

#if PHONGRT_AVX512_KERNELS
PHONGRT_TARGET_AVX512 void key_lanes_avx512(int lanes, const uint32_t* seed, SobolKeyLanes& keys) {
  key_lanes(lanes, seed, keys);
}

PHONGRT_TARGET_AVX512 void sobol_lanes_avx512(int lanes, const uint32_t* index, const SobolKeyLanes& keys, float* u,
                                              float* v) {
  sobol_lanes(lanes, index, keys, u, v);
}
#endif

}  // namespace

Vec2 concentric_disk(Vec2 u) {
  const Vec2 o = 2.0f * u - Vec2(1.0f);
  if (o.x == 0.0f && o.y == 0.0f) return Vec2(0.0f);
  float r, theta;
  if (std::abs(o.x) > std::abs(o.y)) {
    r = o.x;
    theta = (kPi / 4.0f) * (o.y / o.x);
  } else {
    r = o.y;
    theta = kPi / 2.0f - (kPi / 4.0f) * (o.x / o.y);
  }
  return r * Vec2(std::cos(theta), std::sin(theta));
}

void orthonormal_basis(Vec3 n, Vec3& t, Vec3& b) {
  const float sign = std::copysign(1.0f, n.z);
  const float a = -1.0f / (sign + n.z);
  const float c = n.x * n.y * a;
  t = Vec3(1.0f + sign * n.x * n.x * a, sign * c, -sign * n.x);
  b = Vec3(c, sign + n.y * n.y * a, -n.y);
}

Vec2 sobol_owen_2d(uint32_t index, uint32_t seed) {
  uint32_t d0, d1;
  sobol_owen_bits(index, shuffle_key(seed), first_key(seed), second_key(seed), d0, d1);
  return {bits_to_unit_float(d0), bits_to_unit_float(d1)};
}

void sobol_owen_keys_lanes(int lanes, const uint32_t* seed, SobolKeyLanes& keys) {
  lanes = std::min(lanes, kMaxLanes);  // the key arrays' size
  if (lanes <= 0) return;
#if PHONGRT_AVX512_KERNELS
  if (best_isa() == Isa::avx512) return key_lanes_avx512(lanes, seed, keys);
#endif
  key_lanes_baseline(lanes, seed, keys);
}

void sobol_owen_2d_lanes(int lanes, const uint32_t* index, const SobolKeyLanes& keys, float* u, float* v) {
  lanes = std::min(lanes, kMaxLanes);
  if (lanes <= 0) return;
#if PHONGRT_AVX512_KERNELS
  if (best_isa() == Isa::avx512) return sobol_lanes_avx512(lanes, index, keys, u, v);
#endif
  sobol_lanes_baseline(lanes, index, keys, u, v);
}

void sobol_owen_2d_lanes(int lanes, const uint32_t* index, const uint32_t* seed, float* u, float* v) {
  for (int start = 0; start < lanes; start += kMaxLanes) {  // in runs of kMaxLanes: the keys' size
    const int run = std::min(lanes - start, kMaxLanes);
    SobolKeyLanes keys;
    sobol_owen_keys_lanes(run, seed + start, keys);
    sobol_owen_2d_lanes(run, index + start, keys, u + start, v + start);
  }
}

}  // namespace phongrt
