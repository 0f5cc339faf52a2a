// phongrt/reflection.h — the reflection models, written once: Phong and Blinn-Phong, in their classic
// textbook form and in two normalised forms. Pure functions of unit vectors and colours: no Embree, no
// scene, so a ray tracer, a rasterizer and a test all call the very same code.
#pragma once

#include "phongrt/math.h"

#include <cstdint>

namespace phongrt {

/// Which specular lobe: Phong's max(R·V, 0)^n or Blinn's max(N·H, 0)^n.
enum class ReflectionModel { phong, blinn_phong };

/// How the lobes are scaled.
enum class LobeNormalization {
  classic,     ///< kd·(N·L) + ks·lobe^n: the textbook / fixed-function formulas (DESIGN.md §3). Default.
  normalized,  ///< energy-normalised: Lambert kd/π, Blinn ks·(n+8)/(8π)·lobe·(N·L), Phong ks·(n+2)/(2π)·lobe·(N·L).
  three,       ///< three.js MeshPhongMaterial: kd/π, Schlick-Fresnel ks, (n+2)/(8π)·(N·H)^n, all times N·L.
};

/// The material side of one evaluation: reflectances and exponent, already texture-modulated.
struct ReflectionParams {
  Color kd{0.8f};        ///< diffuse reflectance
  Color ks{1.0f};        ///< specular reflectance (F0 for the `three` normalisation)
  float shininess = 32;  ///< the exponent n of the chosen lobe
  ReflectionModel model = ReflectionModel::blinn_phong;
  LobeNormalization normalization = LobeNormalization::classic;
};

/// One light's reflected colour per unit of incident light, split by lobe.
struct Reflection {
  Color diffuse{0.0f};
  Color specular{0.0f};
};

/// Reflection of light arriving from `to_light` towards `to_viewer` at a surface with unit normal
/// `normal` (all three unit vectors pointing away from the surface). Specular is 0 where N·L ≤ 0.
/// The one-lane case of reflect_light_lanes.
Reflection reflect_light(Vec3 normal, Vec3 to_light, Vec3 to_viewer, const ReflectionParams& params);

/// reflect_light's inputs for up to kMaxLanes evaluations, one array per component (structure of arrays),
/// so that the lanes are evaluated side by side in SIMD registers.
struct ReflectionLanes {
  float normal[3][kMaxLanes], to_light[3][kMaxLanes], to_viewer[3][kMaxLanes];
  float kd[3][kMaxLanes], ks[3][kMaxLanes];
  float shininess[kMaxLanes];
  int32_t phong_lobe[kMaxLanes];  ///< non-zero: the lane's model is Phong (see uses_phong_lobe)
};

/// Per lane: the diffuse and specular colours of reflect_light.
struct ReflectionLanesResult {
  float diffuse[3][kMaxLanes], specular[3][kMaxLanes];
};

/// True when `model` under `normalization` uses Phong's R·V lobe (three.js's Phong material is always Blinn's).
inline bool uses_phong_lobe(ReflectionModel model, LobeNormalization normalization) {
  return model == ReflectionModel::phong && normalization != LobeNormalization::three;
}

/// reflect_light for lanes [0, lanes) of `in` (lanes ≤ kMaxLanes), all with `normalization`. The models have one
/// implementation, these lane loops; the renderer's shading kernels inline the same loops for a whole packet.
void reflect_light_lanes(int lanes, LobeNormalization normalization, const ReflectionLanes& in,
                         ReflectionLanesResult& out);

/// x^n for x > 0 (0 for x ≤ 0, even for n = 0), as exp2(n·log2 x) with both factors by polynomials: within
/// about 3·10⁻⁷·(1 + |n·log2 x|) relative of the exact power, 0 below 2⁻¹²⁶. Branch-free, so that the
/// lanes of a loop vectorise; the lobes' power.
float lobe_power(float x, float n);

/// The ambient term ka·ia (ka·ia/π under the `three` normalisation, as three.js divides by π). Inline: shading
/// asks for it at every point of a textured material.
inline Color ambient_reflection(Color ka, Color ambient_light, LobeNormalization normalization) {
  const Color term = ka * ambient_light;
  return normalization == LobeNormalization::three ? term / kPi : term;
}

/// Schlick's approximation of Fresnel reflectance, in three.js's spherical-Gaussian form
/// F = F0 + (1 − F0)·2^((−5.55473·v·h − 6.98316)·v·h) (Karis 2013, "Real Shading in UE4").
Color schlick_fresnel(Color f0, float v_dot_h);

/// The Phong exponent that gives about the same highlight as a Blinn-Phong exponent, and back:
/// the angle between N and H is about half the angle between R and V, so n_blinn ≈ 4·n_phong.
inline float phong_from_blinn_exponent(float n_blinn) { return n_blinn / 4.0f; }
inline float blinn_from_phong_exponent(float n_phong) { return n_phong * 4.0f; }

}  // namespace phongrt
