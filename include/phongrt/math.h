// phongrt/math.h — vector types (glm aliases) and the few numeric helpers every module shares:
// transforms of points, vectors and normals, colour-space transfer functions, luminance.
#pragma once

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace phongrt {

using Vec2 = glm::vec2;
using Vec3 = glm::vec3;
using Vec4 = glm::vec4;
using Mat3 = glm::mat3;
using Mat4 = glm::mat4;
/// Linear-light RGB (Rec. 709 / sRGB primaries).
using Color = glm::vec3;

inline constexpr float kPi = 3.14159265358979323846f;
inline constexpr float kInfinity = 3.402823466e+38f;  // FLT_MAX: Embree's "no upper bound"

/// The widest packet shaded at once (Embree's 16-wide packets): the size of every lane array.
inline constexpr int kMaxLanes = 16;

/// Marks a lane loop of an inline function `omp simd` where the library itself compiles it (with -fopenmp-simd and
/// PHONGRT_SIMD_LANE_LOOPS, CMakeLists.txt); elsewhere nothing, so that other code needs no OpenMP flag.
#if defined(PHONGRT_SIMD_LANE_LOOPS)
#define PHONGRT_LANE_LOOP _Pragma("omp simd")
#else
#define PHONGRT_LANE_LOOP
#endif

/// Largest absolute component: the scale a float position's rounding error is proportional to.
inline float max_abs_component(Vec3 v) {
  return std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
}

inline float max_component(Vec3 v) { return std::max({v.x, v.y, v.z}); }

/// Applies an affine transform to a point.
inline Vec3 transform_point(const Mat4& m, Vec3 p) { return Vec3(m * Vec4(p, 1.0f)); }

/// Applies the linear part of a transform to a direction.
inline Vec3 transform_vector(const Mat4& m, Vec3 v) { return Mat3(m) * v; }

/// The matrix that transforms normals: the inverse-transpose of the linear part.
inline Mat3 normal_matrix(const Mat4& m) { return glm::transpose(glm::inverse(Mat3(m))); }

/// Normalises v, or returns `fallback` when v has no usable direction (zero, tiny or NaN).
inline Vec3 safe_normalize(Vec3 v, Vec3 fallback) {
  const float len2 = glm::dot(v, v);
  if (!(len2 > 1e-30f) || !std::isfinite(len2)) return fallback;
  return v * (1.0f / std::sqrt(len2));
}

inline bool is_finite(Vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

/// Rec. 709 relative luminance of a linear colour.
inline float luminance(Color c) { return 0.2126f * c.r + 0.7152f * c.g + 0.0722f * c.b; }

/// sRGB opto-electronic transfer function (IEC 61966-2-1, the piecewise curve), for x in [0, 1].
inline float srgb_encode(float linear) {
  return linear <= 0.0031308f ? 12.92f * linear : 1.055f * std::pow(linear, 1.0f / 2.4f) - 0.055f;
}

/// Inverse of srgb_encode: decodes an sRGB-encoded value in [0, 1] to linear light.
inline float srgb_decode(float encoded) {
  return encoded <= 0.04045f ? encoded / 12.92f : std::pow((encoded + 0.055f) / 1.055f, 2.4f);
}

}  // namespace phongrt
