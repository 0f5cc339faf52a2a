// reflection_lanes.h — the reflection models' lane loops (reflection.cpp's reflect_light_lanes, and the shading
// kernels, which inline them for a whole packet): the one implementation of the models. Private to the library.
#pragma once

#include "phongrt/reflection.h"

#include <algorithm>
#include <bit>

namespace phongrt::reflection_detail {

// 2^y for y ≤ 128, 0 below 2^−126: y = k + r with k an integer and |r| ≤ ½; 2^r = e^(r·ln 2) by its Taylor
// series to degree 7 (truncation below 6·10⁻⁹ for |r·ln 2| ≤ 0.347), 2^k put into the exponent bits.
[[gnu::always_inline]] inline float exp2_poly(float y) {
  y = std::min(y, 127.99f);
  const float clamped = std::max(y, -126.0f);
  // Round to nearest by the 1.5·2²³ trick (|y| < 2²²): no rounding instruction needed, so it vectorises.
  const float k = (clamped + 12582912.0f) - 12582912.0f;
  const float t = (clamped - k) * 0.693147181f;
  float p = 1.0f / 5040.0f;
  p = p * t + 1.0f / 720.0f;
  p = p * t + 1.0f / 120.0f;
  p = p * t + 1.0f / 24.0f;
  p = p * t + 1.0f / 6.0f;
  p = p * t + 0.5f;
  p = p * t + 1.0f;
  p = p * t + 1.0f;
  const float scale = std::bit_cast<float>(static_cast<uint32_t>(static_cast<int32_t>(k) + 127) << 23);
  return y < -126.0f ? 0.0f : p * scale;
}

// log2 x for finite x > 0: x = m·2^e with m in [√½, √2), ln m = 2·atanh(s) with s = (m − 1)/(m + 1), |s| ≤ 0.172,
// by its series to s⁹ (truncation below 3·10⁻⁹ relative). Subnormals are scaled up by 2²³ first.
[[gnu::always_inline]] inline float log2_poly(float x) {
  const bool subnormal = x < 1.17549435e-38f;
  const float scaled = subnormal ? x * 8388608.0f : x;
  const uint32_t bits = std::bit_cast<uint32_t>(scaled);
  float e = static_cast<float>(static_cast<int32_t>(bits >> 23) - 127) - (subnormal ? 23.0f : 0.0f);
  float m = std::bit_cast<float>((bits & 0x007fffffu) | 0x3f800000u);  // [1, 2)
  const bool high = m > 1.41421356f;
  m = high ? 0.5f * m : m;
  e = high ? e + 1.0f : e;
  const float f = m - 1.0f;  // exact (Sterbenz)
  const float s = f / (2.0f + f);
  const float s2 = s * s;
  float p = 1.0f / 9.0f;
  p = p * s2 + 1.0f / 7.0f;
  p = p * s2 + 1.0f / 5.0f;
  p = p * s2 + 1.0f / 3.0f;
  p = p * s2 + 1.0f;
  return e + (2.0f * s * p) * 1.44269504f;  // ln m / ln 2
}

[[gnu::always_inline]] inline float power_poly(float x, float n) {
  const float safe = x > 0.0f ? (x <= 3.4e38f ? x : 1.0f) : 1.0f;  // nested selects, not &&: no branch  // NaN, ≤ 0 and ∞ are answered by the select
  return x > 0.0f ? exp2_poly(n * log2_poly(safe)) : 0.0f;
}

// The models for lanes [0, lanes), with one instantiation per normalisation and three branch-free loops
// (geometry, power, colours) that vectorise: in one loop, the compiler would move the power under the
// N·L > 0 test and leave branches.
template <LobeNormalization kNormalization>
[[gnu::always_inline]] inline void reflect_lanes(int lanes, const ReflectionLanes& in, ReflectionLanesResult& out) {
  float n_dot_l[kMaxLanes], cos_lobe[kMaxLanes], v_dot_h[kMaxLanes], lobe[kMaxLanes], fresnel[kMaxLanes];
  constexpr bool kThree = kNormalization == LobeNormalization::three;  // only three.js's form has a Fresnel factor
#pragma omp simd
  for (int i = 0; i < lanes; ++i) {
    const float nx = in.normal[0][i], ny = in.normal[1][i], nz = in.normal[2][i];
    const float lx = in.to_light[0][i], ly = in.to_light[1][i], lz = in.to_light[2][i];
    const float vx = in.to_viewer[0][i], vy = in.to_viewer[1][i], vz = in.to_viewer[2][i];
    n_dot_l[i] = nx * lx + ny * ly + nz * lz;
    // Specular lobe cosine: Phong R·V with R = 2(N·L)N − L, or Blinn N·H with H = normalize(L + V) (N where
    // L = −V leaves H undefined).
    float hx = lx + vx, hy = ly + vy, hz = lz + vz;
    const float h2 = hx * hx + hy * hy + hz * hz;
    // Usable: above 1e-30 and finite (NaN fails both); nested selects, not &&, keep the loop branch-free.
    const float usable = h2 > 1e-30f ? (h2 <= 3.40282347e38f ? 1.0f : 0.0f) : 0.0f;
    const float inv_length = 1.0f / std::sqrt(usable != 0.0f ? h2 : 1.0f);
    hx = usable != 0.0f ? hx * inv_length : nx;
    hy = usable != 0.0f ? hy * inv_length : ny;
    hz = usable != 0.0f ? hz * inv_length : nz;
    const float n_dot_h = nx * hx + ny * hy + nz * hz;
    const float two_n_dot_l = 2.0f * n_dot_l[i];
    const float r_dot_v = (two_n_dot_l * nx - lx) * vx + (two_n_dot_l * ny - ly) * vy + (two_n_dot_l * nz - lz) * vz;
    cos_lobe[i] = in.phong_lobe[i] ? r_dot_v : n_dot_h;
    const float raw_v_dot_h = vx * hx + vy * hy + vz * hz;
    v_dot_h[i] = raw_v_dot_h > 0.0f ? (raw_v_dot_h < 1.0f ? raw_v_dot_h : 1.0f) : 0.0f;
  }
#pragma omp simd
  for (int i = 0; i < lanes; ++i) {
    lobe[i] = power_poly(cos_lobe[i], in.shininess[i]);
    // Schlick's factor in three.js's form (schlick_fresnel).
    if constexpr (kThree) fresnel[i] = exp2_poly((-5.55473f * v_dot_h[i] - 6.98316f) * v_dot_h[i]);
  }
#pragma omp simd
  for (int i = 0; i < lanes; ++i) {
    // Per-channel factors: diffuse = kd·diffuse_scale, specular = ks·specular_scale (classic, normalised) or
    // F_Schlick(ks, V·H)·specular_scale (three). Light behind the surface (or NaN): no diffuse, no highlight,
    // by the clamped N·L and the 0/1 factor `lit` (exact products, no selects: the loop stays branch-free).
    const float n = in.shininess[i];
    const float lit_n_dot_l = n_dot_l[i] > 0.0f ? n_dot_l[i] : 0.0f;
    const float lit = n_dot_l[i] > 0.0f ? 1.0f : 0.0f;
    float diffuse_scale = lit_n_dot_l, specular_scale = lobe[i] * lit;
    if constexpr (kNormalization == LobeNormalization::normalized) {
      // Energy-normalised lobes: Blinn-Phong (n+8)/(8π), Phong (n+2)/(2π); Lambert 1/π.
      const float scale = in.phong_lobe[i] ? (n + 2.0f) * (0.5f / kPi) : (n + 8.0f) * (0.125f / kPi);
      diffuse_scale = lit_n_dot_l / kPi;
      specular_scale = scale * lobe[i] * lit_n_dot_l;
    } else if constexpr (kNormalization == LobeNormalization::three) {
      // three.js BRDF_BlinnPhong: F_Schlick(ks, V·H) · G(=1/4) · D_BlinnPhong((n+2)/(2π)·(N·H)^n).
      diffuse_scale = lit_n_dot_l / kPi;
      specular_scale = (n + 2.0f) * (0.125f / kPi) * lobe[i] * lit_n_dot_l;
    }
    const auto channel = [&](int c) {
      const float ks = in.ks[c][i];
      out.diffuse[c][i] = in.kd[c][i] * diffuse_scale;
      if constexpr (kThree) {
        out.specular[c][i] = (ks + (1.0f - ks) * fresnel[i]) * specular_scale;
      } else {
        out.specular[c][i] = ks * specular_scale;
      }
    };
    channel(0);
    channel(1);
    channel(2);
  }
}

}  // namespace phongrt::reflection_detail
