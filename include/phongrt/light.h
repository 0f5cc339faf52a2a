// phongrt/light.h — light sources, a closed set held in a std::variant, and the one operation shading
// needs of any of them: sample_light(), which turns a light into {to_light, distance, radiance} at a point.
#pragma once

#include "phongrt/math.h"

#include <cstdint>
#include <string>
#include <variant>

namespace phongrt {

/// How a positional light's radiance falls off with distance d.
enum class Attenuation {
  none,            ///< constant: what a textbook shader does
  inverse_square,  ///< 1/d²
  gltf,            ///< KHR_lights_punctual: clamp(1 − (d/range)⁴, 0, 1)/d²; just 1/d² without a range
  three,           ///< three.js: saturate(1 − (d/range)⁴)² / max(d², 0.01) (decay 2; window 1 without a range)
};

/// How a spot light's cone fades from the inner to the outer angle.
enum class SpotFalloff {
  gltf,        ///< KHR_lights_punctual: t², t = clamp((cosθ − cos outer)/(cos inner − cos outer), 0, 1)
  smoothstep,  ///< three.js: smoothstep(cos outer, cos inner, cosθ)
};

/// A point light; with radius > 0 it is a sphere light (soft shadows).
struct PointLight {
  Vec3 position{0.0f};
  float radius = 0.0f;
};

/// A distant light. `direction` is the way the light travels (glTF: the node's −Z).
struct DirectionalLight {
  Vec3 direction{0.0f, -1.0f, 0.0f};
  float angular_diameter_radians = 0.0f;  ///< > 0: a disc in the sky (the sun: 0.0093 rad)
};

/// A spot light with a smooth cone between the inner and outer half-angles.
struct SpotLight {
  Vec3 position{0.0f};
  Vec3 direction{0.0f, -1.0f, 0.0f};
  float inner_cone_radians = 0.0f;
  float outer_cone_radians = kPi / 4.0f;
  SpotFalloff falloff = SpotFalloff::gltf;
};

/// A one-sided disc emitter facing along `normal`.
struct DiskLight {
  Vec3 position{0.0f};
  Vec3 normal{0.0f, -1.0f, 0.0f};
  float radius = 0.5f;
};

/// A one-sided parallelogram emitter: corner + s·edge1 + t·edge2, facing along edge1 × edge2.
struct QuadLight {
  Vec3 corner{0.0f};
  Vec3 edge1{1.0f, 0.0f, 0.0f};
  Vec3 edge2{0.0f, 0.0f, 1.0f};
};

using LightShape = std::variant<PointLight, DirectionalLight, SpotLight, DiskLight, QuadLight>;

struct Light {
  std::string name;
  LightShape shape;
  Color color{1.0f};
  float intensity = 1.0f;  ///< candela for point/spot/area, lux for directional (glTF units)
  Attenuation attenuation = Attenuation::none;
  float range = 0.0f;      ///< glTF range window; 0 = infinite
  int shadow_samples = 1;  ///< shadow rays per pixel sample (area lights; 1 for a point)
  bool enabled = true;
  bool cast_shadows = true;
};

/// A light as seen from one point: where it is, how far, and how much arrives (before the surface).
struct LightSample {
  Vec3 to_light{0.0f, 1.0f, 0.0f};  ///< unit direction from the point towards the light
  float distance = 0.0f;            ///< to the sampled point of the light; kInfinity for a distant light
  Color radiance{0.0f};             ///< light arriving at the point (colour × intensity × falloff)
};

/// Samples `light` from `point`. `u` in [0,1)² picks the point on an area light or the sun's disc;
/// lights without extent ignore it. Area lights act as point lights at the sampled point, carrying
/// the light's full intensity (so averaging the samples keeps the light's brightness).
LightSample sample_light(const Light& light, Vec3 point, Vec2 u);

/// sample_light's results for up to kMaxLanes points, one array per component (structure of arrays).
struct LightSampleLanes {
  float to_light[3][kMaxLanes];
  float distance[kMaxLanes];
  float radiance[3][kMaxLanes];

  LightSample sample(int lane) const {
    LightSample s;
    s.to_light = Vec3(to_light[0][lane], to_light[1][lane], to_light[2][lane]);
    s.distance = distance[lane];
    s.radiance = Color(radiance[0][lane], radiance[1][lane], radiance[2][lane]);
    return s;
  }
};

/// sample_light for the lanes [0, lanes) of a packet whose `active` entry is non-zero, into `out` (inactive lanes
/// get zeros: no direction, no light): the light's type is dispatched once for the packet, and a point light is
/// sampled lane-parallel. The points are structure of arrays, `point[c][lane]` (an inactive lane's are read, not
/// used). The one implementation: sample_light is its one-lane case.
void sample_light_lanes(const Light& light, int lanes, const int32_t* active, const float (&point)[3][kMaxLanes],
                        const Vec2* u, LightSampleLanes& out);

/// True when the light has an extent and so needs several shadow samples for soft shadows.
bool is_area_light(const Light& light);

/// The distance factor of `attenuation` at distance d (with the glTF range window when range > 0).
float distance_attenuation(Attenuation attenuation, float distance, float range);

/// The spot cone factor for cos θ = dot(spot direction, −to_light).
float spot_cone_factor(const SpotLight& spot, float cos_theta);

}  // namespace phongrt
