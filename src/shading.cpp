// shading.cpp — the shading modes and the per-packet light loop.
#include "phongrt/shading.h"

#include "phongrt/sampling.h"
#include "isa_target.h"
#include "reflection_lanes.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <limits>
#include <type_traits>

namespace phongrt {
namespace {

// Shadow rays stop this fraction short of the light, so geometry that coincides with an area light's
// surface (a lamp's own mesh) does not block it.
constexpr float kShadowRayShortening = 1e-4f;

// A cosine-distributed direction about unit `n` (Malley's method: the concentric disc lifted to the
// hemisphere).
Vec3 cosine_hemisphere(Vec3 n, Vec2 u) {
  const Vec2 d = concentric_disk(u);
  const float z = std::sqrt(std::max(0.0f, 1.0f - glm::dot(d, d)));
  Vec3 t, b;
  orthonormal_basis(n, t, b);
  return d.x * t + d.y * b + z * n;
}

// True when `light` looks the same from every point (a directional light without a disc): shading then
// samples it once per packet instead of once per evaluation.
bool is_uniform(const Light& light) {
  const auto* sun = std::get_if<DirectionalLight>(&light.shape);
  return sun && !(sun->angular_diameter_radians > 0.0f);  // the test sample_light makes
}

}  // namespace

void reflection_params(const Material& material, const MaterialSample& sample, const ShadingOptions& options,
                       ReflectionParams& params) {
  params.kd = sample.kd;
  params.ks = options.specular.value_or(sample.ks);
  params.model = material.model.value_or(options.model);
  float shininess = shininess_for(material, params.model);
  if (sample.blinn_shininess) {
    shininess = params.model == ReflectionModel::blinn_phong ? *sample.blinn_shininess
                                                             : phong_from_blinn_exponent(*sample.blinn_shininess);
  }
  params.shininess = options.shininess.value_or(shininess);
  params.normalization = options.normalization;
}

MaterialTerms material_terms(const ShadingContext& context, const Material& material, const Vec2 uv[2]) {
  const ShadingOptions& options = context.options;
  const MaterialSample sample = evaluate_material(material, context.scene->textures, uv);
  MaterialTerms terms;
  reflection_params(material, sample, options, terms.params);
  terms.ambient = ambient_reflection(sample.ka, options.ambient_light.value_or(context.scene->ambient),
                                     options.normalization);
  terms.emission = sample.emission;
  terms.albedo = sample.albedo;
  return terms;
}

void prepare_uniform_terms(ShadingContext& context) {
  const std::vector<Material>& materials = context.scene->materials;
  context.uniform_terms.assign(materials.size(), MaterialTerms{});
  const Vec2 uv[2] = {Vec2(0.0f), Vec2(0.0f)};  // (an untextured material reads none)
  for (size_t m = 0; m < materials.size(); ++m) {
    if (is_uniform(materials[m])) context.uniform_terms[m] = material_terms(context, materials[m], uv);
  }
  const std::vector<Light>& lights = context.scene->lights;
  context.uniform_light_samples.assign(lights.size(), LightSample{});
  for (size_t l = 0; l < lights.size(); ++l) {
    // (The sample ignores the point and u: shade_packet's per-packet form.)
    if (is_uniform(lights[l])) context.uniform_light_samples[l] = sample_light(lights[l], Vec3(0.0f), Vec2(0.5f));
  }
}

namespace {

// The material terms of a packet's lanes, as ReflectionLanes holds them (its kd, ks, shininess and phong_lobe).
struct MaterialLanes {
  float kd[3][kMaxLanes], ks[3][kMaxLanes];
  float shininess[kMaxLanes];
  int32_t phong_lobe[kMaxLanes];
};

// Lane `lane` of `to` (ReflectionLanes or MaterialLanes) from `params`.
template <typename Lanes>
void set_material(Lanes& to, int lane, const ReflectionParams& params) {
  for (int c = 0; c < 3; ++c) {
    to.kd[c][lane] = params.kd[c];
    to.ks[c][lane] = params.ks[c];
  }
  to.shininess[lane] = params.shininess;
  to.phong_lobe[lane] = uses_phong_lobe(params.model, params.normalization) ? 1 : 0;
}

// The active lanes of [0, lanes) of `params` as material lanes (zeros elsewhere: inactive lanes' params are not
// read, callers may not have them).
MaterialLanes material_lanes(int lanes, const int32_t* active, const ReflectionParams* params) {
  MaterialLanes m{};
  for (int lane = 0; lane < lanes; ++lane) {
    if (active[lane]) set_material(m, lane, params[lane]);
  }
  return m;
}

}  // namespace

void set_material_lane(ReflectionLanes& in, int lane, const ReflectionParams& params) { set_material(in, lane, params); }

namespace {

// Where the shading mode evaluates the reflection model, per lane, for the whole packet: at the hit with the
// shading normal (phong), at the centroid with the face normal (flat), or at the three vertices with their
// normals, blended by the barycentrics (gouraud). Normals, views and material terms are filled once; each
// light only changes to_light.
struct EvaluationLanes {
  int points = 1;
  float position[3][3][kMaxLanes];  // [point][component][lane]
  float weight[3][kMaxLanes];
  ReflectionLanes in[3];
};

// One light's unshadowed contribution per lane, structure of arrays: what illuminate() gives one hit.
struct ContributionLanes {
  float diffuse[3][kMaxLanes], specular[3][kMaxLanes];
  LightSampleLanes at_hit;     // the light as seen from the hit itself (where the shadow ray goes)
  int32_t facing[kMaxLanes];  // the light is on the side the mode's normal faces

  Color diffuse_at(int lane) const { return {diffuse[0][lane], diffuse[1][lane], diffuse[2][lane]}; }
  Color specular_at(int lane) const { return {specular[0][lane], specular[1][lane], specular[2][lane]}; }
  LightContribution contribution(int lane) const {
    LightContribution c;
    c.diffuse = diffuse_at(lane);
    c.specular = specular_at(lane);
    c.at_hit = at_hit.sample(lane);
    c.facing = facing[lane] != 0;
    return c;
  }
};

}  // namespace
}  // namespace phongrt

// The packet kernels, once per instruction set (isa_kernels.h).
#define PHONGRT_KERNELS_FILE "shading_kernels.inc"
#include "isa_kernels.h"

namespace phongrt {

// The kernels in the form best_isa() names.
#if PHONGRT_AVX512_KERNELS
#define PHONGRT_KERNEL(name) (best_isa() == Isa::avx512 ? avx512_kernels::name : baseline_kernels::name)
#else
#define PHONGRT_KERNEL(name) baseline_kernels::name
#endif

void illuminate(const SurfacePoint& sp, const ReflectionParams& params, const Light& light, Vec2 u,
                const Viewer& viewer, ShadingMode mode, LightContribution& c) {
  PHONGRT_KERNEL(illuminate_kernel)(sp, params, light, u, viewer, mode, c);
}

void illuminate_packet(const int32_t* active, const SurfaceLanes& sp, const ReflectionParams* params,
                       const Light& light, const Vec2* u, const Viewer& viewer, ShadingMode mode, LightContribution* c) {
  PHONGRT_KERNEL(illuminate_packet_kernel)(active, sp, params, light, u, viewer, mode, c);
}

void illuminate_packet(int lanes, const SurfaceLanes& sp, const ReflectionParams* params, const Light& light,
                       const Vec2* u, const Viewer& viewer, ShadingMode mode, LightContribution* c) {
  lanes = std::clamp(lanes, 0, kMaxLanes);
  if (lanes == 0) return;
  int32_t active[kMaxLanes] = {};
  for (int lane = 0; lane < lanes; ++lane) active[lane] = -1;
  illuminate_packet(active, sp, params, light, u, viewer, mode, c);
}

int evaluation_points(ShadingMode mode) { return mode == ShadingMode::gouraud ? 3 : 1; }

void prepare_lanes(const int32_t* active, const SurfaceLanes& sp, const ReflectionParams* params, const Viewer& viewer,
                   ShadingMode mode, PreparedPoint* points) {
  PHONGRT_KERNEL(prepare_lanes_kernel)(active, sp, params, viewer, mode, points);
}

void illuminate_prepared(int points, const PreparedPoint* prepared, LobeNormalization normalization,
                         const LightSampleLanes& sample, ReflectionLanes& in, ReflectionLanesResult& out) {
  PHONGRT_KERNEL(illuminate_prepared_kernel)(points, prepared, normalization, sample, in, out);
}

int shadow_ray_count(const Light& light) { return is_area_light(light) ? std::max(1, light.shadow_samples) : 1; }

Vec2 shadow_sample_point(const Light& light, int count, uint32_t x, uint32_t y, uint32_t s, int j,
                         uint32_t light_index, uint32_t seed) {
  if (!is_area_light(light)) return Vec2(0.5f);
  return sobol_owen_2d(s * static_cast<uint32_t>(count) + static_cast<uint32_t>(j),
                       pattern_seed(x, y, SampleDimension::shadow, light_index, seed));
}

void shadow_sample_points(const Light& light, int count, uint32_t x, uint32_t y, uint32_t s, int j0, int n,
                          uint32_t light_index, uint32_t seed, Vec2* u) {
  n = std::clamp(n, 0, kMaxLanes);
  if (!is_area_light(light)) {
    std::fill(u, u + n, Vec2(0.5f));
    return;
  }
  uint32_t index[kMaxLanes], seeds[kMaxLanes];
  float su[kMaxLanes], sv[kMaxLanes];
  const uint32_t pattern = pattern_seed(x, y, SampleDimension::shadow, light_index, seed);
  for (int k = 0; k < n; ++k) {
    index[k] = s * static_cast<uint32_t>(count) + static_cast<uint32_t>(j0 + k);
    seeds[k] = pattern;
  }
  sobol_owen_2d_lanes(n, index, seeds, su, sv);
  for (int k = 0; k < n; ++k) u[k] = Vec2(su[k], sv[k]);
}

Ray shadow_ray(const SurfacePoint& sp, const LightSample& ls) {
  return shadow_ray(sp.position, shadow_ray_origin(sp, ls.to_light), ls);
}

Ray shadow_ray(Vec3 position, Vec3 origin, const LightSample& ls) {
  Ray ray;
  ray.origin = origin;
  if (ls.distance < kInfinity) {
    // Unnormalised: t = 1 at the light's sample point.
    ray.direction = position + ls.to_light * ls.distance - ray.origin;
    ray.tfar = 1.0f - kShadowRayShortening;
  } else {
    ray.direction = ls.to_light;
    ray.tfar = kInfinity;
  }
  return ray;
}

template <int W>
void shade_packet(const ShadingContext& context, const ShadingBatch<W>& batch, ShadedBatch<W>& out,
                  uint64_t& shadow_rays) {
  PHONGRT_KERNEL(template shade_packet<W>)(context, batch, out, shadow_rays);
}

template void shade_packet<8>(const ShadingContext&, const ShadingBatch<8>&, ShadedBatch<8>&, uint64_t&);
template void shade_packet<16>(const ShadingContext&, const ShadingBatch<16>&, ShadedBatch<16>&, uint64_t&);

}  // namespace phongrt
