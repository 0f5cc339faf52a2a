// light.cpp — sampling each light type into a LightSample: glTF falloff and cone, sphere and sun cones,
// disk and quad emitters.
#include "phongrt/light.h"

#include "phongrt/sampling.h"
#include "isa_target.h"

namespace phongrt {
namespace {

// distance_attenuation() for one kind, as a select-only function the lane loops inline (and vectorise).
template <Attenuation kind>
[[gnu::always_inline]] inline float attenuate(float distance, float range) {
  if constexpr (kind == Attenuation::none) {
    return 1.0f;
  } else if constexpr (kind == Attenuation::inverse_square) {
    return 1.0f / std::max(distance * distance, 1e-12f);
  } else {
    // KHR_lights_punctual's recommended window clamp(1 − (d/r)⁴, 0, 1) / d²; three.js getDistanceAttenuation
    // (physically correct lights, decay 2) squares the window.
    const float ratio = distance / range;
    const float w = std::clamp(1.0f - ratio * ratio * ratio * ratio, 0.0f, 1.0f);
    if constexpr (kind == Attenuation::gltf) {
      return (range > 0.0f ? w : 1.0f) / std::max(distance * distance, 1e-12f);
    } else {
      return (range > 0.0f ? w * w : 1.0f) / std::max(distance * distance, 0.01f);
    }
  }
}

// Uniformly samples a direction within the cone of half-angle acos(cos_max) around unit `axis`.
Vec3 sample_cone(Vec3 axis, float cos_max, Vec2 u) {
  const float cos_theta = 1.0f - u.x * (1.0f - cos_max);
  const float sin_theta = std::sqrt(std::max(0.0f, 1.0f - cos_theta * cos_theta));
  const float phi = 2.0f * kPi * u.y;
  Vec3 t, b;
  orthonormal_basis(axis, t, b);
  return glm::normalize(sin_theta * std::cos(phi) * t + sin_theta * std::sin(phi) * b + cos_theta * axis);
}

// A point light at `target` seen from `point`, before any emitter or cone factor.
LightSample toward(Vec3 target, Vec3 point, const Light& light) {
  const Vec3 offset = target - point;
  const float distance = glm::length(offset);
  LightSample sample;
  sample.distance = distance;
  sample.to_light = distance > 0.0f ? offset / distance : Vec3(0.0f, 1.0f, 0.0f);
  sample.radiance = light.color * light.intensity * distance_attenuation(light.attenuation, distance, light.range);
  return sample;
}

struct Sampler {
  const Light& light;
  Vec3 point;
  Vec2 u;

  LightSample operator()(const PointLight& p) const {
    const Vec3 axis = p.position - point;
    const float d2 = glm::dot(axis, axis);
    if (p.radius <= 0.0f || d2 <= p.radius * p.radius) return toward(p.position, point, light);
    // Sphere light: a direction uniformly in the cone the sphere subtends; the distance is to its surface.
    const float d = std::sqrt(d2);
    const float sin2_max = p.radius * p.radius / d2;
    const float cos_max = std::sqrt(std::max(0.0f, 1.0f - sin2_max));
    const Vec3 dir = sample_cone(axis / d, cos_max, u);
    const float along = glm::dot(dir, axis);  // ray-sphere: t = along − sqrt(along² − (d² − r²))
    const float t = along - std::sqrt(std::max(0.0f, along * along - (d2 - p.radius * p.radius)));
    LightSample sample;
    sample.to_light = dir;
    sample.distance = t;
    // The sphere shades like a point light at its centre: same intensity, same distance falloff.
    sample.radiance = light.color * light.intensity * distance_attenuation(light.attenuation, d, light.range);
    return sample;
  }

  LightSample operator()(const DirectionalLight& s) const {
    const Vec3 to_light = -safe_normalize(s.direction, Vec3(0.0f, -1.0f, 0.0f));
    LightSample sample;
    sample.distance = kInfinity;
    sample.radiance = light.color * light.intensity;
    sample.to_light = s.angular_diameter_radians > 0.0f
                          ? sample_cone(to_light, std::cos(0.5f * s.angular_diameter_radians), u)
                          : to_light;
    return sample;
  }

  LightSample operator()(const SpotLight& s) const {
    LightSample sample = toward(s.position, point, light);
    const Vec3 axis = safe_normalize(s.direction, Vec3(0.0f, -1.0f, 0.0f));
    sample.radiance *= spot_cone_factor(s, glm::dot(axis, -sample.to_light));
    return sample;
  }

  LightSample operator()(const DiskLight& disk) const {
    const Vec3 n = safe_normalize(disk.normal, Vec3(0.0f, -1.0f, 0.0f));
    Vec3 t, b;
    orthonormal_basis(n, t, b);
    const Vec2 q = disk.radius * concentric_disk(u);
    LightSample sample = toward(disk.position + q.x * t + q.y * b, point, light);
    sample.radiance *= std::max(0.0f, glm::dot(n, -sample.to_light));  // one-sided Lambertian emitter
    return sample;
  }

  LightSample operator()(const QuadLight& quad) const {
    const Vec3 n = safe_normalize(glm::cross(quad.edge1, quad.edge2), Vec3(0.0f, -1.0f, 0.0f));
    LightSample sample = toward(quad.corner + u.x * quad.edge1 + u.y * quad.edge2, point, light);
    sample.radiance *= std::max(0.0f, glm::dot(n, -sample.to_light));  // one-sided Lambertian emitter
    return sample;
  }
};

}  // namespace

float distance_attenuation(Attenuation attenuation, float distance, float range) {
  switch (attenuation) {
    case Attenuation::none:
      return attenuate<Attenuation::none>(distance, range);
    case Attenuation::inverse_square:
      return attenuate<Attenuation::inverse_square>(distance, range);
    case Attenuation::gltf:
      return attenuate<Attenuation::gltf>(distance, range);
    case Attenuation::three:
      return attenuate<Attenuation::three>(distance, range);
  }
  return 1.0f;
}

float spot_cone_factor(const SpotLight& spot, float cos_theta) {
  const float cos_outer = std::cos(spot.outer_cone_radians);
  const float cos_inner = std::cos(spot.inner_cone_radians);
  if (spot.falloff == SpotFalloff::smoothstep) {
    // GLSL smoothstep(cos outer, cos inner, cosθ).
    const float t = std::clamp((cos_theta - cos_outer) / std::max(cos_inner - cos_outer, 1e-6f), 0.0f, 1.0f);
    return t * t * (3.0f - 2.0f * t);
  }
  // KHR_lights_punctual: scale = 1/max(0.001, cos inner − cos outer), offset = −cos outer · scale.
  const float scale = 1.0f / std::max(0.001f, cos_inner - cos_outer);
  const float t = std::clamp(cos_theta * scale - cos_outer * scale, 0.0f, 1.0f);
  return t * t;
}

namespace {

// A point light without extent for the lanes [0, lanes), lane-parallel: toward() with the same operations in the
// same order; inactive lanes get zeros.
template <Attenuation kind>
[[gnu::always_inline]] inline void point_lanes(const Light& light, const PointLight& p, int lanes, const int32_t* active,
                                               const float (&point)[3][kMaxLanes], LightSampleLanes& out) {
  const Color emitted = light.color * light.intensity;
  const float range = light.range;
#pragma omp simd
  for (int lane = 0; lane < lanes; ++lane) {
    const bool on = active[lane] != 0;
    const float ox = p.position.x - point[0][lane], oy = p.position.y - point[1][lane], oz = p.position.z - point[2][lane];
    const float distance = std::sqrt(ox * ox + oy * oy + oz * oz);  // glm::length
    const bool away = distance > 0.0f;
    out.to_light[0][lane] = on && away ? ox / distance : 0.0f;
    out.to_light[1][lane] = on ? (away ? oy / distance : 1.0f) : 0.0f;
    out.to_light[2][lane] = on && away ? oz / distance : 0.0f;
    out.distance[lane] = on ? distance : 0.0f;
    const float falloff = attenuate<kind>(distance, range);
    for (int c = 0; c < 3; ++c) out.radiance[c][lane] = on ? emitted[c] * falloff : 0.0f;
  }
}

[[gnu::always_inline]] inline void sample_lanes(const Light& light, int lanes, const int32_t* active,
                                                const float (&point)[3][kMaxLanes], const Vec2* u,
                                                LightSampleLanes& out) {
  const auto put = [&out](int lane, const LightSample& sample) {
    for (int c = 0; c < 3; ++c) out.to_light[c][lane] = sample.to_light[c], out.radiance[c][lane] = sample.radiance[c];
    out.distance[lane] = sample.distance;
  };
  const LightSample none{Vec3(0.0f), 0.0f, Color(0.0f)};
  const auto* p = std::get_if<PointLight>(&light.shape);
  if (!p || !(p->radius <= 0.0f)) {  // (the lane-parallel case is the Sampler's radius test)
    std::visit(
        [&](const auto& shape) {
          for (int lane = 0; lane < lanes; ++lane) {
            const Vec3 at(point[0][lane], point[1][lane], point[2][lane]);
            put(lane, active[lane] ? Sampler{light, at, u[lane]}(shape) : none);
          }
        },
        light.shape);
    return;
  }
  switch (light.attenuation) {
    case Attenuation::none:
      return point_lanes<Attenuation::none>(light, *p, lanes, active, point, out);
    case Attenuation::inverse_square:
      return point_lanes<Attenuation::inverse_square>(light, *p, lanes, active, point, out);
    case Attenuation::gltf:
      return point_lanes<Attenuation::gltf>(light, *p, lanes, active, point, out);
    case Attenuation::three:
      return point_lanes<Attenuation::three>(light, *p, lanes, active, point, out);
  }
  for (int lane = 0; lane < lanes; ++lane) put(lane, none);  // (no other attenuation exists)
}

#if PHONGRT_AVX512_KERNELS
PHONGRT_TARGET_AVX512 void sample_lanes_avx512(const Light& light, int lanes, const int32_t* active,
                                               const float (&point)[3][kMaxLanes], const Vec2* u,
                                               LightSampleLanes& out) {
  sample_lanes(light, lanes, active, point, u, out);
}
#endif

}  // namespace

void sample_light_lanes(const Light& light, int lanes, const int32_t* active, const float (&point)[3][kMaxLanes],
                        const Vec2* u, LightSampleLanes& out) {
  lanes = std::clamp(lanes, 0, kMaxLanes);
#if PHONGRT_AVX512_KERNELS
  if (best_isa() == Isa::avx512) return sample_lanes_avx512(light, lanes, active, point, u, out);
#endif
  sample_lanes(light, lanes, active, point, u, out);
}

LightSample sample_light(const Light& light, Vec3 point, Vec2 u) {
  const int32_t active = -1;
  float at[3][kMaxLanes];
  for (int c = 0; c < 3; ++c) at[c][0] = point[c];
  LightSampleLanes one;
  sample_light_lanes(light, 1, &active, at, &u, one);
  return one.sample(0);
}

bool is_area_light(const Light& light) {
  if (const auto* p = std::get_if<PointLight>(&light.shape)) return p->radius > 0.0f;
  if (const auto* d = std::get_if<DirectionalLight>(&light.shape)) return d->angular_diameter_radians > 0.0f;
  return std::holds_alternative<DiskLight>(light.shape) || std::holds_alternative<QuadLight>(light.shape);
}

}  // namespace phongrt
