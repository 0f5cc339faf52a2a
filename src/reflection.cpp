// reflection.cpp — the reflection models' public entry points (reflect_light, reflect_light_lanes, lobe_power,
// schlick_fresnel): Phong (1975) and Blinn-Phong (1977) lobes, classic and normalised, from reflection_lanes.h.
#include "phongrt/reflection.h"

#include "reflection_lanes.h"

namespace phongrt {

using reflection_detail::exp2_poly;
using reflection_detail::power_poly;
using reflection_detail::reflect_lanes;

float lobe_power(float x, float n) { return power_poly(x, n); }

Color schlick_fresnel(Color f0, float v_dot_h) {
  const float fresnel = exp2_poly((-5.55473f * v_dot_h - 6.98316f) * v_dot_h);
  return f0 + (Color(1.0f) - f0) * fresnel;
}

// Compiled for AVX-512 and AVX2 as well, chosen at load time from what the CPU has: the loops are the same
// IEEE operations in wider registers (no FMA contraction in ISO C++ mode), so every clone gives the same bits.
[[gnu::target_clones("avx512f", "avx2", "default")]]
void reflect_light_lanes(int lanes, LobeNormalization normalization, const ReflectionLanes& in,
                         ReflectionLanesResult& out) {
  lanes = std::clamp(lanes, 0, kMaxLanes);
  switch (normalization) {
    case LobeNormalization::classic:
      return reflect_lanes<LobeNormalization::classic>(lanes, in, out);
    case LobeNormalization::normalized:
      return reflect_lanes<LobeNormalization::normalized>(lanes, in, out);
    case LobeNormalization::three:
      return reflect_lanes<LobeNormalization::three>(lanes, in, out);
  }
}

Reflection reflect_light(Vec3 normal, Vec3 to_light, Vec3 to_viewer, const ReflectionParams& params) {
  ReflectionLanes in;
  for (int c = 0; c < 3; ++c) {
    in.normal[c][0] = normal[c], in.to_light[c][0] = to_light[c], in.to_viewer[c][0] = to_viewer[c];
    in.kd[c][0] = params.kd[c], in.ks[c][0] = params.ks[c];
  }
  in.shininess[0] = params.shininess;
  in.phong_lobe[0] = uses_phong_lobe(params.model, params.normalization) ? 1 : 0;
  ReflectionLanesResult out;
  reflect_light_lanes(1, params.normalization, in, out);
  return {Color(out.diffuse[0][0], out.diffuse[1][0], out.diffuse[2][0]),
          Color(out.specular[0][0], out.specular[1][0], out.specular[2][0])};
}

}  // namespace phongrt
