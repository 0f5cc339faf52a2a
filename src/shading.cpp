// shading.cpp — the shading modes and the per-packet light loop.
#include "phongrt/shading.h"

#include "phongrt/sampling.h"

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

// One evaluation of the reflection model for light from `light` at point `p` with normal `n`; `uniform`
// (optional) is the light's sample when it is the same from every point.
Reflection evaluate_at(Vec3 p, Vec3 n, const ReflectionParams& params, const Light& light, const LightSample* uniform,
                       Vec2 u, const Viewer& viewer, LightSample* sample_out = nullptr) {
  const LightSample sample = uniform ? *uniform : sample_light(light, p, u);
  if (sample_out) *sample_out = sample;
  const Reflection r = reflect_light(n, sample.to_light, viewer.to_viewer(p), params);
  return {r.diffuse * sample.radiance, r.specular * sample.radiance};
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

namespace {

// illuminate(), with the light's sample given when it is uniform (is_uniform).
void illuminate_with(const SurfacePoint& sp, const ReflectionParams& params, const Light& light,
                     const LightSample* uniform, Vec2 u, const Viewer& viewer, ShadingMode mode, LightContribution& c) {
  const auto sample_at = [&](Vec3 p) { return uniform ? *uniform : sample_light(light, p, u); };
  Reflection r;
  switch (mode) {
    case ShadingMode::phong:
      r = evaluate_at(sp.position, sp.shading_normal, params, light, uniform, u, viewer, &c.at_hit);
      break;
    case ShadingMode::gouraud:
      // The unshadowed model at each vertex (its position, normal and view direction), blended.
      for (int i = 0; i < 3; ++i) {
        const Reflection ri = evaluate_at(sp.vertex_position[i], sp.vertex_normal[i], params, light, uniform, u, viewer);
        r.diffuse += sp.barycentric[i] * ri.diffuse;
        r.specular += sp.barycentric[i] * ri.specular;
      }
      c.at_hit = sample_at(sp.position);
      break;
    case ShadingMode::flat: {
      const Vec3 centroid = (sp.vertex_position[0] + sp.vertex_position[1] + sp.vertex_position[2]) / 3.0f;
      r = evaluate_at(centroid, sp.geometric_normal, params, light, uniform, u, viewer);
      c.at_hit = sample_at(sp.position);
      break;
    }
  }
  c.diffuse = r.diffuse;
  c.specular = r.specular;
  c.facing = glm::dot(mode_normal(sp, mode), c.at_hit.to_light) > 0.0f;
}

}  // namespace

void illuminate(const SurfacePoint& sp, const ReflectionParams& params, const Light& light, Vec2 u,
                const Viewer& viewer, ShadingMode mode, LightContribution& c) {
  illuminate_with(sp, params, light, nullptr, u, viewer, mode, c);
}

int shadow_ray_count(const Light& light) { return is_area_light(light) ? std::max(1, light.shadow_samples) : 1; }

Vec2 shadow_sample_point(const Light& light, int count, uint32_t x, uint32_t y, uint32_t s, int j,
                         uint32_t light_index, uint32_t seed) {
  if (!is_area_light(light)) return Vec2(0.5f);
  return sobol_owen_2d(s * static_cast<uint32_t>(count) + static_cast<uint32_t>(j),
                       pattern_seed(x, y, SampleDimension::shadow, light_index, seed));
}

Ray shadow_ray(const SurfacePoint& sp, const LightSample& ls) {
  Ray ray;
  ray.origin = shadow_ray_origin(sp, ls.to_light);
  if (ls.distance < kInfinity) {
    // Unnormalised: t = 1 at the light's sample point.
    ray.direction = sp.position + ls.to_light * ls.distance - ray.origin;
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
    const SurfacePoint& sp = batch.surface[lane];
    const Material& material = scene.materials[sp.material];
    if (previous >= 0 && batch.surface[previous].material == sp.material && is_uniform(material)) {
      params[lane] = params[previous];
      out.ambient[lane] = out.ambient[previous];
      out.emission[lane] = out.emission[previous];
      out.albedo[lane] = out.albedo[previous];
      out.color[lane] = out.color[previous];
      previous = lane;
      continue;
    }
    previous = lane;
    const MaterialSample sample = evaluate_material(material, scene.textures, sp.uv);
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
        const SurfacePoint& sp = batch.surface[lane];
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
      for (int j = 0; j < samples; ++j) {
        RayPacket<W> rays;
        LaneMask<W> traced;
        LightContribution c[W];
        for (int lane = 0; lane < W; ++lane) {
          if (!batch.active.lanes[lane]) continue;
          const SurfacePoint& sp = batch.surface[lane];
          const Vec2 u = shadow_sample_point(light, samples, batch.pixel_x[lane], batch.pixel_y[lane],
                                             batch.sample_index[lane], j, static_cast<uint32_t>(l), context.seed);
          illuminate_with(sp, params[lane], light, uniform, u, context.viewer, options.mode, c[lane]);
          const bool contributes = !is_zero(c[lane].diffuse) || !is_zero(c[lane].specular);
          if (!trace || !c[lane].facing || !(contributes || context.trace_every_light)) continue;
          rays.set_ray(lane, shadow_ray(sp, c[lane].at_hit));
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
          bool visible = c[lane].facing;
          if (!visible) {
            // Facing away: the surface itself blocks the light.
            r.occluder = batch.surface[lane].object;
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
            r.diffuse += c[lane].diffuse;
            r.specular += c[lane].specular;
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
