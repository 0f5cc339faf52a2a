// phongrt/sampling.h — deterministic sample patterns. Every random number is a pure function of
// (pixel, sample index, dimension, seed), so an image does not depend on the thread schedule.
// Pixel, shadow and AO patterns come from Owen-scrambled Sobol points (Burley 2020, "Practical
// Hash-based Owen Scrambling", JCGT 9(4)), stratified for every power-of-two prefix.
#pragma once

#include "phongrt/math.h"

#include <cstdint>

namespace phongrt {

/// Avalanching 32-bit integer mix (the MurmurHash3 finaliser).
inline uint32_t mix_bits(uint32_t h) {
  h ^= h >> 16;
  h *= 0x85ebca6bu;
  h ^= h >> 13;
  h *= 0xc2b2ae35u;
  h ^= h >> 16;
  return h;
}

/// Hashes a list of integers into one well-mixed 32-bit value.
inline uint32_t hash_values(uint32_t a, uint32_t b = 0, uint32_t c = 0, uint32_t d = 0) {
  uint32_t h = mix_bits(a + 0x9e3779b9u);
  h = mix_bits(h ^ (b + 0x7f4a7c15u));
  h = mix_bits(h ^ (c + 0x94d049bbu));
  return mix_bits(h ^ (d + 0x3c6ef372u));
}

/// Maps 32 random bits to a float in [0, 1).
inline float bits_to_unit_float(uint32_t bits) { return static_cast<float>(bits >> 8) * 0x1.0p-24f; }

/// Purposes of sample dimensions, so different uses of one pixel never share a pattern.
enum class SampleDimension : uint32_t { pixel = 1, shadow = 2, ambient_occlusion = 3, lens = 4 };

/// The i-th point of an Owen-scrambled, index-shuffled 2D Sobol sequence seeded by `seed`.
Vec2 sobol_owen_2d(uint32_t index, uint32_t seed);

/// sobol_owen_2d(index[i], seed[i]) = (u[i], v[i]) for i < lanes, bit for bit: a packet's points at once, in SIMD
/// registers where the CPU has them.
void sobol_owen_2d_lanes(int lanes, const uint32_t* index, const uint32_t* seed, float* u, float* v);

/// The three scramble keys sobol_owen_2d derives from each lane's seed (the index shuffle's and each dimension's).
/// A pattern drawn at several indices (a pixel's samples, an area light's shadow samples) derives them once.
struct SobolKeyLanes {
  uint32_t shuffle[kMaxLanes], first[kMaxLanes], second[kMaxLanes];
};

/// The keys of seed[i] for i < lanes.
void sobol_owen_keys_lanes(int lanes, const uint32_t* seed, SobolKeyLanes& keys);

/// sobol_owen_2d_lanes() from the seeds' keys (sobol_owen_keys_lanes of the same lanes): the same points, bit for bit.
void sobol_owen_2d_lanes(int lanes, const uint32_t* index, const SobolKeyLanes& keys, float* u, float* v);

/// Maps the unit square to the unit disc, keeping stratification (Shirley & Chiu 1997, concentric map).
Vec2 concentric_disk(Vec2 u);

/// An orthonormal basis (t, b) completing unit vector n (Duff et al. 2017, "Building an orthonormal
/// basis, revisited").
void orthonormal_basis(Vec3 n, Vec3& t, Vec3& b);

/// Per-pixel seed of one pattern: a function of the pixel, the purpose, an extra key (a light) and the
/// user's seed.
inline uint32_t pattern_seed(uint32_t x, uint32_t y, SampleDimension dimension, uint32_t key, uint32_t seed) {
  return hash_values(x, y ^ (static_cast<uint32_t>(dimension) << 24), key, seed);
}

}  // namespace phongrt
