// shading.cpp — the shading modes and the per-packet light loop.
#include "phongrt/shading.h"

#include "phongrt/sampling.h"

#include <algorithm>
#include <cstring>

namespace phongrt {
namespace {

// Shadow rays stop this fraction short of the light, so geometry that coincides with an area light's
// surface (a lamp's own mesh) does not block it.
constexpr float kShadowRayShortening = 1e-4f;

bool is_zero(Color c) { return c.r <= 0.0f && c.g <= 0.0f && c.b <= 0.0f; }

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

void set_material_lane(ReflectionLanes& in, int lane, const ReflectionParams& params) {
  for (int c = 0; c < 3; ++c) {
    in.kd[c][lane] = params.kd[c];
    in.ks[c][lane] = params.ks[c];
  }
  in.shininess[lane] = params.shininess;
  in.phong_lobe[lane] = uses_phong_lobe(params.model, params.normalization) ? 1 : 0;
}

namespace {

// Where the shading mode evaluates the reflection model, per lane, for the whole packet: at the hit with the
// shading normal (phong), at the centroid with the face normal (flat), or at the three vertices with their
// normals, blended by the barycentrics (gouraud). Normals, views and material terms are filled once; each
// light only changes to_light.
struct EvaluationLanes {
  int points = 1;
  Vec3 position[3][kMaxLanes];
  float weight[3][kMaxLanes];
  ReflectionLanes in[3];
};

void prepare_evaluations(int lanes, const int32_t* active, const SurfaceLanes& sp, const ReflectionParams* lane_params,
                         const Viewer& viewer, ShadingMode mode, EvaluationLanes& ev) {
  const ReflectionParams none{Color(0.0f), Color(0.0f), 0.0f};
  ev.points = mode == ShadingMode::gouraud ? 3 : 1;
  for (int e = 0; e < ev.points; ++e) {
    ReflectionLanes& in = ev.in[e];
    // Where the mode evaluates, as arrays: flat shading's centroid is formed per lane below.
    const float (*point)[kMaxLanes] = mode == ShadingMode::gouraud ? sp.vertex_position[e] : sp.position;
    const float (*normal)[kMaxLanes] = mode == ShadingMode::gouraud ? sp.vertex_normal[e]
                                       : mode == ShadingMode::flat  ? sp.geometric_normal
                                                                    : sp.shading_normal;
    for (int lane = 0; lane < lanes; ++lane) {
      Vec3 p(0.0f), n(0.0f);  // inactive lanes: zeros, which reflect nothing
      float weight = 0.0f;
      if (active[lane]) {
        if (mode == ShadingMode::flat) {
          for (int c = 0; c < 3; ++c) {
            p[c] = (sp.vertex_position[0][c][lane] + sp.vertex_position[1][c][lane] + sp.vertex_position[2][c][lane]) / 3.0f;
          }
        } else {
          p = Vec3(point[0][lane], point[1][lane], point[2][lane]);
        }
        n = Vec3(normal[0][lane], normal[1][lane], normal[2][lane]);
        // Gouraud: the unshadowed model at each vertex (its position, normal and view direction), blended.
        weight = mode == ShadingMode::gouraud ? sp.barycentric[e][lane] : 1.0f;
      }
      const Vec3 to_viewer = active[lane] ? viewer.to_viewer(p) : Vec3(0.0f);
      const ReflectionParams& params = active[lane] ? lane_params[lane] : none;
      ev.position[e][lane] = p;
      ev.weight[e][lane] = weight;
      for (int c = 0; c < 3; ++c) {
        in.normal[c][lane] = n[c];
        in.to_viewer[c][lane] = to_viewer[c];
        in.to_light[c][lane] = 0.0f;
      }
      set_material_lane(in, lane, params);
    }
  }
}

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

// Evaluation point e (of `points`) lit by `sample`: the model with the light's directions (written into `in`),
// × its radiance, into the lanes' light; over gouraud's vertices blended as Color sums (0, then += weight · term
// per vertex).
template <int lanes>
void light_point(int e, int points, LobeNormalization normalization, const LightSampleLanes& sample,
                 const float* weight, ReflectionLanes& in, float (*diffuse)[kMaxLanes], float (*specular)[kMaxLanes]) {
  for (int k = 0; k < 3; ++k) {
    for (int lane = 0; lane < lanes; ++lane) in.to_light[k][lane] = sample.to_light[k][lane];
  }
  ReflectionLanesResult result;
  reflect_light_lanes(lanes, normalization, in, result);
  for (int k = 0; k < 3; ++k) {
    for (int lane = 0; lane < lanes; ++lane) {
      const float d = result.diffuse[k][lane] * sample.radiance[k][lane];
      const float s = result.specular[k][lane] * sample.radiance[k][lane];
      if (points == 1) {
        diffuse[k][lane] = d, specular[k][lane] = s;
      } else {
        if (e == 0) diffuse[k][lane] = specular[k][lane] = 0.0f;
        diffuse[k][lane] += weight[lane] * d;
        specular[k][lane] += weight[lane] * s;
      }
    }
  }
}

// One light's unshadowed contribution (sampled with u[lane]) for the active lanes of `lanes` (≤ kMaxLanes), into
// `c` (inactive lanes hold zeros); `uniform` (optional) is the light's sample when it is the same from every
// point (is_uniform).
template <int lanes>
void illuminate_lanes(const int32_t* active, const SurfaceLanes& sp, EvaluationLanes& ev,
                      LobeNormalization normalization, const Light& light, const LightSample* uniform, const Vec2* u,
                      ShadingMode mode, ContributionLanes& c) {
  // The light as seen from each lane's point `p`, into `sample`: every lane is written, inactive ones with zeros
  // (as sample_light_lanes writes them).
  const auto sample_at = [&](const Vec3* p, LightSampleLanes& sample) {
    if (!uniform) return sample_light_lanes(light, lanes, active, p, u, sample);
    for (int lane = 0; lane < lanes; ++lane) {
      const bool on = active[lane] != 0;
      for (int k = 0; k < 3; ++k) {
        sample.to_light[k][lane] = on ? uniform->to_light[k] : 0.0f;
        sample.radiance[k][lane] = on ? uniform->radiance[k] : 0.0f;
      }
      sample.distance[lane] = on ? uniform->distance : 0.0f;
    }
  };
  LightSampleLanes elsewhere;  // the light at a vertex or the centroid (gouraud, flat)
  for (int e = 0; e < ev.points; ++e) {
    LightSampleLanes& sample = mode == ShadingMode::phong ? c.at_hit : elsewhere;  // phong: at the hit itself
    sample_at(ev.position[e], sample);
    light_point<lanes>(e, ev.points, normalization, sample, ev.weight[e], ev.in[e], c.diffuse, c.specular);
  }
  if (mode != ShadingMode::phong) {  // the light as seen from the hit itself
    Vec3 position[lanes];
    for (int lane = 0; lane < lanes; ++lane) position[lane] = active[lane] ? sp.position_at(lane) : Vec3(0.0f);
    sample_at(position, c.at_hit);
  }
  const float (*normal)[kMaxLanes] = mode == ShadingMode::flat ? sp.geometric_normal : sp.shading_normal;  // mode_normal
  for (int lane = 0; lane < lanes; ++lane) {
    c.facing[lane] = 0;
    if (!active[lane]) continue;  // (the record of an inactive lane need not be set)
    const float facing = normal[0][lane] * c.at_hit.to_light[0][lane] + normal[1][lane] * c.at_hit.to_light[1][lane] +
                         normal[2][lane] * c.at_hit.to_light[2][lane];  // glm::dot
    c.facing[lane] = facing > 0.0f ? 1 : 0;
  }
}

}  // namespace

void illuminate(const SurfacePoint& sp, const ReflectionParams& params, const Light& light, Vec2 u,
                const Viewer& viewer, ShadingMode mode, LightContribution& c) {
  const int32_t active = -1;
  SurfaceLanes one;
  one.set(0, sp);
  EvaluationLanes ev;
  prepare_evaluations(1, &active, one, &params, viewer, mode, ev);
  ContributionLanes lanes;
  illuminate_lanes<1>(&active, one, ev, params.normalization, light, nullptr, &u, mode, lanes);
  c = lanes.contribution(0);
}

void illuminate_packet(const int32_t* active, const SurfaceLanes& sp, const ReflectionParams* params,
                       const Light& light, const Vec2* u, const Viewer& viewer, ShadingMode mode, LightContribution* c) {
  EvaluationLanes ev;
  prepare_evaluations(kMaxLanes, active, sp, params, viewer, mode, ev);
  // A directional light without a disc is sampled once (as shade_packet does: the sample ignores P and u).
  LightSample uniform_sample;
  const LightSample* uniform = nullptr;
  if (is_uniform(light)) {
    uniform_sample = sample_light(light, Vec3(0.0f), Vec2(0.5f));
    uniform = &uniform_sample;
  }
  // All lanes share one normalisation in a packet (reflection_params copies the options').
  ContributionLanes out;
  illuminate_lanes<kMaxLanes>(active, sp, ev, params[0].normalization, light, uniform, u, mode, out);
  for (int lane = 0; lane < kMaxLanes; ++lane) {
    if (active[lane]) c[lane] = out.contribution(lane);
  }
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
  EvaluationLanes ev;
  prepare_evaluations(kMaxLanes, active, sp, params, viewer, mode, ev);
  for (int e = 0; e < ev.points; ++e) {
    for (int c = 0; c < 3; ++c) {
      std::copy(ev.in[e].normal[c], ev.in[e].normal[c] + kMaxLanes, points[e].normal[c]);
      std::copy(ev.in[e].to_viewer[c], ev.in[e].to_viewer[c] + kMaxLanes, points[e].to_viewer[c]);
    }
    std::copy(ev.weight[e], ev.weight[e] + kMaxLanes, points[e].weight);
  }
}

void illuminate_prepared(int points, const PreparedPoint* prepared, LobeNormalization normalization,
                         const LightSampleLanes& sample, ReflectionLanes& in, ReflectionLanesResult& out) {
  for (int e = 0; e < points; ++e) {
    const PreparedPoint& point = prepared[e];
    // Rows of a fixed size, which the compiler copies inline (a copy of the whole arrays became memmove calls).
    for (int c = 0; c < 3; ++c) {
      std::memcpy(in.normal[c], point.normal[c], sizeof in.normal[c]);
      std::memcpy(in.to_viewer[c], point.to_viewer[c], sizeof in.to_viewer[c]);
    }
    light_point<kMaxLanes>(e, points, normalization, sample, point.weight, in, out.diffuse, out.specular);
  }
}

int shadow_ray_count(const Light& light) { return is_area_light(light) ? std::max(1, light.shadow_samples) : 1; }

Vec2 shadow_sample_point(const Light& light, int count, uint32_t x, uint32_t y, uint32_t s, int j,
                         uint32_t light_index, uint32_t seed) {
  if (!is_area_light(light)) return Vec2(0.5f);
  return sobol_owen_2d(s * static_cast<uint32_t>(count) + static_cast<uint32_t>(j),
                       pattern_seed(x, y, SampleDimension::shadow, light_index, seed));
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
  const Scene& scene = *context.scene;
  const ShadingOptions& options = context.options;
  const Color ambient_light = options.ambient_light.value_or(scene.ambient);

  // Materials, once per lane: ambient and emission are unlit terms. A lane with the untextured material of
  // the lane before copies that lane's values (the same function of the same inputs).
  ReflectionParams params[W];
  int previous = -1;  // last active lane
  for (int lane = 0; lane < W; ++lane) {
    if (!batch.active.lanes[lane]) continue;
    const uint32_t material_index = batch.surface.material[lane];
    const Material& material = scene.materials[material_index];
    if (previous >= 0 && batch.surface.material[previous] == material_index && is_uniform(material)) {
      params[lane] = params[previous];
      out.ambient[lane] = out.ambient[previous];
      out.emission[lane] = out.emission[previous];
      out.albedo[lane] = out.albedo[previous];
      out.color[lane] = out.color[previous];
      previous = lane;
      continue;
    }
    previous = lane;
    const Vec2 uv[2] = {Vec2(batch.surface.uv[0][0][lane], batch.surface.uv[0][1][lane]),
                        Vec2(batch.surface.uv[1][0][lane], batch.surface.uv[1][1][lane])};
    const MaterialSample sample = evaluate_material(material, scene.textures, uv);
    reflection_params(material, sample, options, params[lane]);
    out.ambient[lane] = ambient_reflection(sample.ka, ambient_light, options.normalization);
    out.emission[lane] = sample.emission;
    out.albedo[lane] = sample.albedo;
    out.color[lane] = out.ambient[lane] + out.emission[lane];
  }

  // Ambient occlusion: cosine-weighted rays about the shading normal, one packet query per AO sample.
  if (options.ao_samples > 0) {
    float open[W] = {};
    for (int j = 0; j < options.ao_samples; ++j) {
      RayPacket<W> rays;
      LaneMask<W> traced;
      for (int lane = 0; lane < W; ++lane) {
        if (!batch.active.lanes[lane]) continue;
        const SurfacePoint sp = batch.surface.point(lane);
        const Vec3 n = mode_normal(sp, options.mode);
        const Vec2 u = sobol_owen_2d(batch.sample_index[lane] * options.ao_samples + j,
                                     pattern_seed(batch.pixel_x[lane], batch.pixel_y[lane],
                                                  SampleDimension::ambient_occlusion, 0, context.seed));
        const Vec3 dir = cosine_hemisphere(n, u);
        if (glm::dot(dir, sp.geometric_normal) <= 0.0f) continue;  // below the true surface: occluded
        Ray ray;
        ray.origin = shadow_ray_origin(sp, dir);
        ray.direction = dir;
        ray.tfar = options.ao_distance;
        rays.set_ray(lane, ray);
        traced.lanes[lane] = -1;
        ++shadow_rays;
      }
      if (traced.any()) context.accel->occluded(rays, traced);
      for (int lane = 0; lane < W; ++lane) {
        if (traced.lanes[lane] && !rays.occluded(lane)) open[lane] += 1.0f;
      }
    }
    for (int lane = 0; lane < W; ++lane) {
      if (!batch.active.lanes[lane]) continue;
      const Color occluded_ambient = out.ambient[lane] * (open[lane] / static_cast<float>(options.ao_samples));
      out.color[lane] += occluded_ambient - out.ambient[lane];
      out.ambient[lane] = occluded_ambient;
    }
  }

  // One light loop for every light type; one packet query per light and shadow sample.
  EvaluationLanes evaluations;
  float lifted[3][kMaxLanes], offset[kMaxLanes];  // where the lanes' shadow rays start (shadow_starts)
  if (!scene.lights.empty()) {
    prepare_evaluations(W, batch.active.lanes, batch.surface, params, context.viewer, options.mode, evaluations);
    if (options.shadows) shadow_starts(batch.surface, W, lifted, offset);
  }
  for (size_t l = 0; l < scene.lights.size(); ++l) {
    const Light& light = scene.lights[l];
    LightResult result[W];
    if (light.enabled) {
      const int samples = shadow_ray_count(light);
      const bool trace = options.shadows && light.cast_shadows;
      // A directional light without a disc is sampled once for the packet (the sample ignores P and u).
      LightSample uniform_sample;
      const LightSample* uniform = nullptr;
      if (is_uniform(light)) {
        uniform_sample = sample_light(light, Vec3(0.0f), Vec2(0.5f));
        uniform = &uniform_sample;
      }
      const bool area = is_area_light(light);
      Vec2 u[W];
      for (int lane = 0; lane < W; ++lane) u[lane] = Vec2(0.5f);  // what shadow_sample_point gives a light without extent
      for (int j = 0; j < samples; ++j) {
        RayPacket<W> rays;
        LaneMask<W> traced;
        ContributionLanes c;
        for (int lane = 0; area && lane < W; ++lane) {
          if (!batch.active.lanes[lane]) continue;
          u[lane] = shadow_sample_point(light, samples, batch.pixel_x[lane], batch.pixel_y[lane],
                                        batch.sample_index[lane], j, static_cast<uint32_t>(l), context.seed);
        }
        illuminate_lanes<W>(batch.active.lanes, batch.surface, evaluations, options.normalization, light, uniform, u,
                            options.mode, c);
        for (int lane = 0; lane < W; ++lane) {
          if (!trace || !c.facing[lane]) continue;  // (facing is 0 on inactive lanes)
          const bool contributes = !is_zero(c.diffuse_at(lane)) || !is_zero(c.specular_at(lane));
          if (!(contributes || context.trace_every_light)) continue;
          const LightSample at_hit = c.at_hit.sample(lane);
          const Vec3 origin = shadow_ray_origin(Vec3(lifted[0][lane], lifted[1][lane], lifted[2][lane]), offset[lane],
                                                batch.surface.geometric_normal_at(lane), at_hit.to_light);
          rays.set_ray(lane, shadow_ray(batch.surface.position_at(lane), origin, at_hit));
          traced.lanes[lane] = -1;
          ++shadow_rays;
        }
        if (traced.any()) {
          if (context.find_occluders) {
            context.accel->intersect(rays, traced);
          } else {
            context.accel->occluded(rays, traced);
          }
        }
        for (int lane = 0; lane < W; ++lane) {
          if (!batch.active.lanes[lane]) continue;
          LightResult& r = result[lane];
          bool visible = c.facing[lane] != 0;
          if (!visible) {
            // Facing away: the surface itself blocks the light.
            r.occluder = batch.surface.object[lane];
            r.occluder_distance = 0.0f;
          } else if (traced.lanes[lane]) {
            const bool blocked = context.find_occluders ? rays.hit(lane) : rays.occluded(lane);
            visible = !blocked;
            if (blocked && context.find_occluders) {
              const float distance = rays.tfar[lane] * glm::length(rays.direction(lane));
              if (distance < r.occluder_distance) {
                r.occluder_distance = distance;
                const uint32_t instance = context.accel->instance_of(rays.geom_id[lane], rays.inst_id[lane]);
                r.occluder = instance < scene.instances.size() ? scene.instances[instance].object : kNoId;
              }
            }
          }
          if (visible) {
            r.diffuse += c.diffuse_at(lane);
            r.specular += c.specular_at(lane);
            r.visibility += 1.0f;
          }
        }
      }
      const float weight = 1.0f / static_cast<float>(samples);
      for (int lane = 0; lane < W; ++lane) {
        if (!batch.active.lanes[lane]) continue;
        LightResult& r = result[lane];
        if (samples > 1) {  // × 1 is exact: skipped
          r.diffuse *= weight;
          r.specular *= weight;
          r.visibility *= weight;
        }
        out.color[lane] += r.diffuse + r.specular;
      }
    }
    if (out.lights) {
      for (int lane = 0; lane < W; ++lane) {
        if (batch.active.lanes[lane]) out.lights[l * W + lane] = result[lane];
      }
    }
  }
}

template void shade_packet<8>(const ShadingContext&, const ShadingBatch<8>&, ShadedBatch<8>&, uint64_t&);
template void shade_packet<16>(const ShadingContext&, const ShadingBatch<16>&, ShadedBatch<16>&, uint64_t&);

}  // namespace phongrt
