// shading_kernels.inc — the per-packet shading kernels. shading.cpp includes this file once per instruction set,
// inside namespace PHONGRT_KERNELS (baseline_kernels, and avx512_kernels under a target pragma): the same source,
// the same IEEE operations in the same order, in registers of 4 or 16 lanes. Lane loops are written branch-free
// (selects, bitwise & and |) so that either form vectorises them.

namespace phongrt {
namespace {
namespace PHONGRT_KERNELS {

// Where the shading mode evaluates the reflection model, per lane, for the whole packet: at the hit with the
// shading normal (phong), at the centroid with the face normal (flat), or at the three vertices with their
// normals, blended by the barycentrics (gouraud). Normals, views and material terms are filled once; each
// light only changes to_light. Lanes [0, lanes) are written; inactive ones with zeros, which reflect nothing.
void prepare_evaluations(int lanes, const int32_t* active, const SurfaceLanes& sp, const MaterialLanes& materials,
                         const Viewer& viewer, ShadingMode mode, EvaluationLanes& ev) {
  ev.points = mode == ShadingMode::gouraud ? 3 : 1;
  const float largest = std::numeric_limits<float>::max();
  const Vec3 eye = viewer.eye, away = -viewer.forward;  // away: the orthographic view, and to_viewer's fallback
  const bool orthographic = viewer.orthographic;
  const bool flat = mode == ShadingMode::flat, gouraud = mode == ShadingMode::gouraud;
  // The mode's choices are made here, outside the lane loops: gcc turns a loop-invariant bool inside a select into a
  // 16-lane mask built bit by bit, some 45 scalar instructions a bool and a packet.
  float centroid[3][kMaxLanes];  // flat shading's point
  if (flat) {
    #pragma omp simd
    for (int lane = 0; lane < lanes; ++lane) {
      for (int c = 0; c < 3; ++c) {
        centroid[c][lane] =
            (sp.vertex_position[0][c][lane] + sp.vertex_position[1][c][lane] + sp.vertex_position[2][c][lane]) / 3.0f;
      }
    }
  }
  static constexpr std::array<float, kMaxLanes> kOnes = [] {
    std::array<float, kMaxLanes> ones{};
    ones.fill(1.0f);
    return ones;
  }();
  for (int e = 0; e < ev.points; ++e) {
    ReflectionLanes& in = ev.in[e];
    // Where the mode evaluates, with which normal, and the weight of its term (gouraud blends its vertices').
    const float (*point)[kMaxLanes] = gouraud ? sp.vertex_position[e] : flat ? centroid : sp.position;
    const float (*normal)[kMaxLanes] = gouraud ? sp.vertex_normal[e] : flat ? sp.geometric_normal : sp.shading_normal;
    const float* blend = gouraud ? sp.barycentric[e] : kOnes.data();
    #pragma omp simd
    for (int lane = 0; lane < lanes; ++lane) {
      const bool on = active[lane] != 0;
      float p[3], n[3], d[3];
      for (int c = 0; c < 3; ++c) {
        p[c] = on ? point[c][lane] : 0.0f;
        n[c] = on ? normal[c][lane] : 0.0f;
        d[c] = eye[c] - p[c];
      }
      ev.weight[e][lane] = on ? blend[lane] : 0.0f;
      // Viewer::to_viewer: safe_normalize(eye − p, away) (an orthographic camera's is set below).
      const float len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];  // glm::dot
      const bool usable = (len2 > 1e-30f) & (len2 <= largest);
      const float scale = 1.0f / std::sqrt(len2);
      for (int c = 0; c < 3; ++c) {
        ev.position[e][c][lane] = p[c];
        in.normal[c][lane] = n[c];
        in.to_viewer[c][lane] = on ? (usable ? d[c] * scale : away[c]) : 0.0f;
        in.to_light[c][lane] = 0.0f;
      }
    }
    if (orthographic) {  // Viewer::to_viewer: the view is `away` from every point
      #pragma omp simd
      for (int lane = 0; lane < lanes; ++lane) {
        for (int c = 0; c < 3; ++c) in.to_viewer[c][lane] = active[lane] != 0 ? away[c] : 0.0f;
      }
    }
    // The material terms; inactive lanes get zeros (a material of no reflectance, Blinn's lobe).
    #pragma omp simd
    for (int lane = 0; lane < lanes; ++lane) {
      const bool on = active[lane] != 0;
      for (int c = 0; c < 3; ++c) {
        in.kd[c][lane] = on ? materials.kd[c][lane] : 0.0f;
        in.ks[c][lane] = on ? materials.ks[c][lane] : 0.0f;
      }
      in.shininess[lane] = on ? materials.shininess[lane] : 0.0f;
      in.phong_lobe[lane] = on ? materials.phong_lobe[lane] : 0;
    }
  }
}

// prepare_evaluations() for lanes whose material terms are given as ReflectionParams.
void prepare_evaluations(int lanes, const int32_t* active, const SurfaceLanes& sp, const ReflectionParams* lane_params,
                         const Viewer& viewer, ShadingMode mode, EvaluationLanes& ev) {
  prepare_evaluations(lanes, active, sp, material_lanes(lanes, active, lane_params), viewer, mode, ev);
}

// Evaluation point e (of `points`) lit by `sample`: the model with the light's directions (written into `in`),
// × its radiance, into the lanes' light; over gouraud's vertices blended as Color sums (0, then += weight · term
// per vertex).
template <int lanes>
void light_point(int e, int points, LobeNormalization normalization, const LightSampleLanes& sample,
                 const float* weight, ReflectionLanes& in, float (*diffuse)[kMaxLanes], float (*specular)[kMaxLanes]) {
  for (int k = 0; k < 3; ++k) {
    for (int lane = 0; lane < lanes; ++lane) in.to_light[k][lane] = sample.to_light[k][lane];
  }
  // The models inlined for a packet of `lanes`: loops of a known length, and no call through the clones' resolver.
  ReflectionLanesResult result;
  switch (normalization) {
    case LobeNormalization::classic:
      reflection_detail::reflect_lanes<LobeNormalization::classic>(lanes, in, result);
      break;
    case LobeNormalization::normalized:
      reflection_detail::reflect_lanes<LobeNormalization::normalized>(lanes, in, result);
      break;
    case LobeNormalization::three:
      reflection_detail::reflect_lanes<LobeNormalization::three>(lanes, in, result);
      break;
  }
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
// point (is_uniform). True if any lane faces the light.
template <int lanes>
bool illuminate_lanes(const int32_t* active, const SurfaceLanes& sp, EvaluationLanes& ev,
                      LobeNormalization normalization, const Light& light, const LightSample* uniform, const Vec2* u,
                      ShadingMode mode, ContributionLanes& c) {
  // The light as seen from each lane's point `p`, into `sample`: every lane is written, inactive ones with zeros
  // (as sample_light_lanes writes them).
  const auto sample_at = [&](const float (&p)[3][kMaxLanes], LightSampleLanes& sample) {
    if (!uniform) return sample_light_lanes(light, lanes, active, p, u, sample);
    // (From locals: read through `uniform` under the select, the loads kept the loop from vectorising.)
    const Vec3 to_light = uniform->to_light;
    const Color radiance = uniform->radiance;
    const float distance = uniform->distance;
    #pragma omp simd
    for (int lane = 0; lane < lanes; ++lane) {
      const bool on = active[lane] != 0;
      for (int k = 0; k < 3; ++k) {
        sample.to_light[k][lane] = on ? to_light[k] : 0.0f;
        sample.radiance[k][lane] = on ? radiance[k] : 0.0f;
      }
      sample.distance[lane] = on ? distance : 0.0f;
    }
  };
  // Which lanes the light is in front of (by the mode's normal, as seen from the hit); true if any.
  const auto face = [&] {
    const float (*normal)[kMaxLanes] = mode == ShadingMode::flat ? sp.geometric_normal : sp.shading_normal;  // mode_normal
    int32_t any = 0;
    #pragma omp simd reduction(|:any)
    for (int lane = 0; lane < lanes; ++lane) {
      const float facing = normal[0][lane] * c.at_hit.to_light[0][lane] + normal[1][lane] * c.at_hit.to_light[1][lane] +
                           normal[2][lane] * c.at_hit.to_light[2][lane];  // glm::dot
      c.facing[lane] = (active[lane] != 0) & (facing > 0.0f);
      any |= c.facing[lane];
    }
    return any != 0;
  };
  if (mode == ShadingMode::phong) {
    // Phong evaluates the model at the hit itself, with the normal that decides facing. Where no lane faces the
    // light (the far sides of the hall's pillars: about a third of its packets), the model's N·L ≤ 0 gives every
    // lane no light (+0, given a finite light and material), so it is not evaluated.
    sample_at(ev.position[0], c.at_hit);
    const bool any_facing = face();
    if (any_facing) {
      light_point<lanes>(0, 1, normalization, c.at_hit, ev.weight[0], ev.in[0], c.diffuse, c.specular);
    } else {
      for (int k = 0; k < 3; ++k) {
        std::fill_n(c.diffuse[k], lanes, 0.0f);
        std::fill_n(c.specular[k], lanes, 0.0f);
      }
    }
    return any_facing;
  }
  LightSampleLanes elsewhere;  // the light at a vertex or the centroid (gouraud, flat)
  for (int e = 0; e < ev.points; ++e) {
    sample_at(ev.position[e], elsewhere);
    light_point<lanes>(e, ev.points, normalization, elsewhere, ev.weight[e], ev.in[e], c.diffuse, c.specular);
  }
  sample_at(sp.position, c.at_hit);  // the light as seen from the hit itself
  return face();
}

void illuminate_kernel(const SurfacePoint& sp, const ReflectionParams& params, const Light& light, Vec2 u,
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

void illuminate_packet_kernel(const int32_t* active, const SurfaceLanes& sp, const ReflectionParams* params,
                              const Light& light, const Vec2* u, const Viewer& viewer, ShadingMode mode,
                              LightContribution* c) {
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

void prepare_lanes_kernel(const int32_t* active, const SurfaceLanes& sp, const ReflectionParams* params,
                          const Viewer& viewer, ShadingMode mode, PreparedPoint* points) {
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

void illuminate_prepared_kernel(int points, const PreparedPoint* prepared, LobeNormalization normalization,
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

// Ambient occlusion: cosine-weighted rays about the shading normal, one packet query per AO sample; scales the
// lanes' ambient terms (and colours) by the share of open rays.
template <int W>
void occlude_ambient(const ShadingContext& context, const ShadingBatch<W>& batch, ShadedBatch<W>& out,
                     uint64_t& shadow_rays) {
  const ShadingOptions& options = context.options;
  float open[W] = {};
  uint32_t seed[W], index[W];  // the lanes' patterns, one seed (and its scramble keys) for all their samples
#pragma omp simd
  for (int lane = 0; lane < W; ++lane) {
    seed[lane] = pattern_seed(batch.pixel_x[lane], batch.pixel_y[lane], SampleDimension::ambient_occlusion, 0,
                              context.seed);
  }
  SobolKeyLanes keys;
  sobol_owen_keys_lanes(W, seed, keys);
  for (int j = 0; j < options.ao_samples; ++j) {
    RayPacket<W> rays;
    LaneMask<W> traced;
    float su[W], sv[W];  // sobol_owen_2d(sample · ao_samples + j, seed), a packet's points at once
    for (int lane = 0; lane < W; ++lane) {
      index[lane] = batch.sample_index[lane] * static_cast<uint32_t>(options.ao_samples) + static_cast<uint32_t>(j);
    }
    sobol_owen_2d_lanes(W, index, keys, su, sv);
    for (int lane = 0; lane < W; ++lane) {
      if (!batch.active.lanes[lane]) continue;
      const SurfacePoint sp = batch.surface.point(lane);
      const Vec3 n = mode_normal(sp, options.mode);
      const Vec2 u(su[lane], sv[lane]);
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
    const float share = open[lane] / static_cast<float>(options.ao_samples);
    for (int c = 0; c < 3; ++c) {
      const float occluded_ambient = out.ambient[c][lane] * share;
      out.color[c][lane] += occluded_ambient - out.ambient[c][lane];
      out.ambient[c][lane] = occluded_ambient;
    }
  }
}

// The material terms of the lanes `on` (0 or -1) of a packet, all on one textured material, every lane at once: the
// material by evaluate_material_lanes, then what reflection_params and ambient_reflection make of each lane's sample
// (the same IEEE operations in the same order). Lanes off `on` keep what `materials` and `out` hold.
template <int W>
void evaluate_textured_lanes(const ShadingContext& context, const Material& material, const SurfaceLanes& surface,
                             Color ambient_light, const int32_t* on, MaterialLanes& materials, ShadedBatch<W>& out) {
  const ShadingOptions& options = context.options;
  MaterialSampleLanes sample;
  evaluate_material_lanes(material, context.scene->textures, W, surface.uv, sample);
  // reflection_params: the options' overrides, the lobe's model and its exponent.
  const ReflectionModel model = material.model.value_or(options.model);
  const bool blinn = model == ReflectionModel::blinn_phong;
  const bool texel_shininess = sample.has_blinn_shininess && !options.shininess;
  const float shininess = options.shininess ? *options.shininess : shininess_for(material, model);
  const int32_t phong_lobe = uses_phong_lobe(model, options.normalization) ? 1 : 0;
  #pragma omp simd
  for (int lane = 0; lane < W; ++lane) {
    const float texel = sample.blinn_shininess[lane];
    const float exponent = texel_shininess ? (blinn ? texel : phong_from_blinn_exponent(texel)) : shininess;
    materials.shininess[lane] = on[lane] ? exponent : materials.shininess[lane];
    materials.phong_lobe[lane] = on[lane] ? phong_lobe : materials.phong_lobe[lane];
  }
  const bool three = options.normalization == LobeNormalization::three;
  for (int c = 0; c < 3; ++c) {
    const float light = ambient_light[c];
    const bool specular = options.specular.has_value();
    const float given = specular ? (*options.specular)[c] : 0.0f;
    #pragma omp simd
    for (int lane = 0; lane < W; ++lane) {
      const bool lane_on = on[lane] != 0;
      const float term = sample.ka[c][lane] * light;  // ambient_reflection
      const float ambient = three ? term / kPi : term;
      materials.kd[c][lane] = lane_on ? sample.kd[c][lane] : materials.kd[c][lane];
      materials.ks[c][lane] = lane_on ? (specular ? given : sample.ks[c][lane]) : materials.ks[c][lane];
      out.ambient[c][lane] = lane_on ? ambient : out.ambient[c][lane];
      out.emission[c][lane] = lane_on ? sample.emission[c][lane] : out.emission[c][lane];
      out.albedo[c][lane] = lane_on ? sample.albedo[c][lane] : out.albedo[c][lane];
      out.color[c][lane] = lane_on ? ambient + sample.emission[c][lane] : out.color[c][lane];
    }
  }
}

template <int W>
void shade_packet(const ShadingContext& context, const ShadingBatch<W>& batch, ShadedBatch<W>& out,
                  uint64_t& shadow_rays) {
  const Scene& scene = *context.scene;
  const ShadingOptions& options = context.options;
  const Color ambient_light = options.ambient_light.value_or(scene.ambient);
  const int32_t* active = batch.active.lanes;
  const SurfaceLanes& surface = batch.surface;
  if (!batch.active.any()) return;  // a packet that hit nothing (sky): nothing to shade

  // Materials: ambient and emission are unlit terms. Each material of the packet is evaluated once, over the lanes
  // on it (packets mostly lie on one): an untextured one at one lane and copied to the others, a textured one at
  // every lane at once.
  // The first material's untextured terms go to every lane, not only to its own: later materials overwrite their
  // lanes, and inactive lanes are read, then discarded by prepare_evaluations' and the block sums' selects. So no
  // lane is left unset and nothing needs clearing first.
  MaterialLanes materials;
  uint32_t pending = 0;  // active lanes whose material is still to be evaluated, a bit each
  for (int lane = 0; lane < W; ++lane) pending |= active[lane] != 0 ? 1u << lane : 0u;
  for (bool first_material = true; pending != 0; first_material = false) {
    const int first = std::countr_zero(pending);
    const uint32_t index = surface.material[first];
    const Material& material = scene.materials[index];
    int32_t on[W];  // the pending lanes on this material
    uint32_t on_bits = 0;
    #pragma omp simd reduction(|:on_bits)
    for (int lane = 0; lane < W; ++lane) {
      const bool lane_on = (((pending >> lane) & 1u) != 0) & (surface.material[lane] == index);
      on[lane] = lane_on ? -1 : 0;
      on_bits |= lane_on ? 1u << lane : 0u;
    }
    pending &= ~on_bits;
    if (!is_uniform(material)) {
      if (first_material) materials = MaterialLanes{};  // a textured material sets only its own lanes
      evaluate_textured_lanes(context, material, surface, ambient_light, on, materials, out);
      continue;
    }
    MaterialTerms evaluated;
    if (index >= context.uniform_terms.size()) {
      const Vec2 uv[2] = {Vec2(surface.uv[0][0][first], surface.uv[0][1][first]),
                          Vec2(surface.uv[1][0][first], surface.uv[1][1][first])};
      evaluated = material_terms(context, material, uv);
    }
    const MaterialTerms& terms = index < context.uniform_terms.size() ? context.uniform_terms[index] : evaluated;
    // The terms in locals (the lane loop's stores cannot alias them), each lane on the material given them.
    const ReflectionParams params = terms.params;
    const Color ambient = terms.ambient, emission = terms.emission, albedo = terms.albedo;
    const int32_t phong_lobe = uses_phong_lobe(params.model, params.normalization) ? 1 : 0;  // set_material's
    const float shininess = params.shininess;
    // Every lane (kEvery: what a lane held before is not read) or the lanes on the material.
    const auto set_lanes = [&](auto every) {
      constexpr bool kEvery = decltype(every)::value;
      for (int c = 0; c < 3; ++c) {
        const float kd = params.kd[c], ks = params.ks[c], a = ambient[c], e = emission[c], albedo_c = albedo[c];
        const float color = a + e;
        #pragma omp simd
        for (int lane = 0; lane < W; ++lane) {
          const bool lane_on = kEvery || on[lane] != 0;
          materials.kd[c][lane] = lane_on ? kd : materials.kd[c][lane];
          materials.ks[c][lane] = lane_on ? ks : materials.ks[c][lane];
          out.ambient[c][lane] = lane_on ? a : out.ambient[c][lane];
          out.emission[c][lane] = lane_on ? e : out.emission[c][lane];
          out.albedo[c][lane] = lane_on ? albedo_c : out.albedo[c][lane];
          out.color[c][lane] = lane_on ? color : out.color[c][lane];
        }
      }
      #pragma omp simd
      for (int lane = 0; lane < W; ++lane) {
        const bool lane_on = kEvery || on[lane] != 0;
        materials.shininess[lane] = lane_on ? shininess : materials.shininess[lane];
        materials.phong_lobe[lane] = lane_on ? phong_lobe : materials.phong_lobe[lane];
      }
    };
    if (first_material) {
      set_lanes(std::true_type{});
    } else {
      set_lanes(std::false_type{});
    }
  }

  if (options.ao_samples > 0) occlude_ambient(context, batch, out, shadow_rays);

  // One light loop for every light type; one packet query per light and shadow sample.
  EvaluationLanes evaluations;
  float lifted[3][kMaxLanes], offset[kMaxLanes];  // where the lanes' shadow rays start (shadow_starts)
  bool have_starts = false;  // found when a shadow ray is first cast: a packet facing no light casts none
  if (!scene.lights.empty()) {
    prepare_evaluations(W, active, surface, materials, context.viewer, options.mode, evaluations);
  }
  for (size_t l = 0; l < scene.lights.size(); ++l) {
    const Light& light = scene.lights[l];
    LightLanes<W> r;
    for (int lane = 0; lane < W; ++lane) {
      for (int k = 0; k < 3; ++k) r.diffuse[k][lane] = r.specular[k][lane] = 0.0f;
      r.visibility[lane] = 0.0f;
      r.occluder[lane] = kNoId;
      r.occluder_distance[lane] = kInfinity;
    }
    if (light.enabled) {
      const int samples = shadow_ray_count(light);
      const bool trace = options.shadows && light.cast_shadows;
      // A directional light without a disc is sampled once for the render, or else for the packet (the sample
      // ignores P and u).
      LightSample uniform_sample;
      const LightSample* uniform = nullptr;
      if (is_uniform(light)) {
        uniform_sample = l < context.uniform_light_samples.size() ? context.uniform_light_samples[l]
                                                                  : sample_light(light, Vec3(0.0f), Vec2(0.5f));
        uniform = &uniform_sample;
      }
      const bool area = is_area_light(light);
      Vec2 u[W];
      for (int lane = 0; lane < W; ++lane) u[lane] = Vec2(0.5f);  // what shadow_sample_point gives a light without extent
      // shadow_sample_point's patterns: one seed per lane for all of the light's samples, a packet's points at once.
      uint32_t index[W];
      SobolKeyLanes keys;  // the seeds' scramble keys, derived once for all of the light's samples
      if (area) {
        uint32_t seed[W];
#pragma omp simd
        for (int lane = 0; lane < W; ++lane) {
          seed[lane] = pattern_seed(batch.pixel_x[lane], batch.pixel_y[lane], SampleDimension::shadow,
                                    static_cast<uint32_t>(l), context.seed);
        }
        sobol_owen_keys_lanes(W, seed, keys);
      }
      for (int j = 0; j < samples; ++j) {
        RayPacket<W> rays;
        LaneMask<W> traced;
        ContributionLanes c;
        if (area) {
          float su[W], sv[W];
          for (int lane = 0; lane < W; ++lane) {
            index[lane] = batch.sample_index[lane] * static_cast<uint32_t>(samples) + static_cast<uint32_t>(j);
          }
          sobol_owen_2d_lanes(W, index, keys, su, sv);
          for (int lane = 0; lane < W; ++lane) u[lane] = active[lane] ? Vec2(su[lane], sv[lane]) : u[lane];
        }
        const bool any_facing =
            illuminate_lanes<W>(active, surface, evaluations, options.normalization, light, uniform, u, options.mode, c);
        const bool cast = trace && any_facing;  // a lane facing away casts nothing: its surface blocks the light
        if (cast && !have_starts) {
          shadow_starts(surface, W, lifted, offset);
          have_starts = true;
        }
        if (cast) {
          // Shadow rays from the lanes that face the light and gain from it (or whose visibility is asked for),
          // every lane written: shadow_ray(position, shadow_ray_origin(lifted, offset, ng, to_light), at_hit).
          #pragma omp simd
          for (int lane = 0; lane < W; ++lane) {
            const float gx = surface.geometric_normal[0][lane], gy = surface.geometric_normal[1][lane],
                        gz = surface.geometric_normal[2][lane];
            const float lx = c.at_hit.to_light[0][lane], ly = c.at_hit.to_light[1][lane], lz = c.at_hit.to_light[2][lane];
            const float side = gx * lx + gy * ly + gz * lz >= 0.0f ? 1.0f : -1.0f;  // glm::dot
            const float lift = side * offset[lane];
            const float ox = lifted[0][lane] + lift * gx, oy = lifted[1][lane] + lift * gy, oz = lifted[2][lane] + lift * gz;
            const float distance = c.at_hit.distance[lane];
            const bool finite = distance < kInfinity;  // unnormalised: t = 1 at the light's sample point
            rays.org_x[lane] = ox, rays.org_y[lane] = oy, rays.org_z[lane] = oz;
            rays.dir_x[lane] = finite ? surface.position[0][lane] + lx * distance - ox : lx;
            rays.dir_y[lane] = finite ? surface.position[1][lane] + ly * distance - oy : ly;
            rays.dir_z[lane] = finite ? surface.position[2][lane] + lz * distance - oz : lz;
            rays.tnear[lane] = 0.0f;
            rays.tfar[lane] = finite ? 1.0f - kShadowRayShortening : kInfinity;
            rays.time[lane] = 0.0f;
            rays.mask[lane] = 0xffffffffu;
            rays.id[lane] = static_cast<uint32_t>(lane);
            rays.flags[lane] = 0;
            rays.geom_id[lane] = kNoId;
            rays.inst_id[lane] = kNoId;
          }
          // Which lanes cast. A facing lane's diffuse term decides on its own unless it is zero; only then is its
          // specular read. So in a packet without such a lane (a branch, predicted, not a select) the query waits
          // for the light's direction but not for the power's long chain of dependent operations, which runs on
          // beside Embree's traversal.
          int32_t unlit = 0;  // a facing lane without diffuse light
          #pragma omp simd reduction(|:unlit)
          for (int lane = 0; lane < W; ++lane) {
            unlit |= (c.facing[lane] != 0) & (c.diffuse[0][lane] <= 0.0f) & (c.diffuse[1][lane] <= 0.0f) &
                     (c.diffuse[2][lane] <= 0.0f);
          }
          uint32_t count = 0;
          if (context.trace_every_light || !unlit) {  // the AOVs want visibility where the light gives nothing too
            #pragma omp simd reduction(+:count)
            for (int lane = 0; lane < W; ++lane) {
              const bool cast = c.facing[lane] != 0;
              traced.lanes[lane] = cast ? -1 : 0;
              count += cast ? 1u : 0u;
            }
          } else {
            #pragma omp simd reduction(+:count)
            for (int lane = 0; lane < W; ++lane) {
              const bool dark = (c.diffuse[0][lane] <= 0.0f) & (c.diffuse[1][lane] <= 0.0f) &
                                (c.diffuse[2][lane] <= 0.0f) & (c.specular[0][lane] <= 0.0f) &
                                (c.specular[1][lane] <= 0.0f) & (c.specular[2][lane] <= 0.0f);  // is_zero of both
              const bool cast = (c.facing[lane] != 0) & !dark;
              traced.lanes[lane] = cast ? -1 : 0;
              count += cast ? 1u : 0u;
            }
          }
          shadow_rays += count;
          if (count > 0) {
            if (context.find_occluders) {
              context.accel->intersect(rays, traced);
            } else {
              context.accel->occluded(rays, traced);
            }
          }
        }
        // Facing away: the surface itself blocks the light. Traced: the ray decides.
        int32_t blocked[W] = {};
        if (cast && context.find_occluders) {
          #pragma omp simd
          for (int lane = 0; lane < W; ++lane) blocked[lane] = ((traced.lanes[lane] != 0) & rays.hit(lane)) ? -1 : 0;
        } else if (cast) {
          #pragma omp simd
          for (int lane = 0; lane < W; ++lane) blocked[lane] = ((traced.lanes[lane] != 0) & rays.occluded(lane)) ? -1 : 0;
        }
        #pragma omp simd
        for (int lane = 0; lane < W; ++lane) {
          const bool facing = c.facing[lane] != 0;
          const bool visible = facing & (blocked[lane] == 0);
          for (int k = 0; k < 3; ++k) {
            r.diffuse[k][lane] += visible ? c.diffuse[k][lane] : 0.0f;
            r.specular[k][lane] += visible ? c.specular[k][lane] : 0.0f;
          }
          r.visibility[lane] += visible ? 1.0f : 0.0f;
          const bool self = (active[lane] != 0) & !facing;
          r.occluder[lane] = self ? surface.object[lane] : r.occluder[lane];
          r.occluder_distance[lane] = self ? 0.0f : r.occluder_distance[lane];
        }
        if (context.find_occluders) {
          for (int lane = 0; lane < W; ++lane) {
            if (!(cast && traced.lanes[lane] && rays.hit(lane))) continue;
            const float distance = rays.tfar[lane] * glm::length(rays.direction(lane));
            if (distance < r.occluder_distance[lane]) {
              r.occluder_distance[lane] = distance;
              const uint32_t instance = context.accel->instance_of(rays.geom_id[lane], rays.inst_id[lane]);
              r.occluder[lane] = instance < scene.instances.size() ? scene.instances[instance].object : kNoId;
            }
          }
        }
      }
      if (samples > 1) {  // × 1 is exact: skipped
        const float weight = 1.0f / static_cast<float>(samples);
        for (int lane = 0; lane < W; ++lane) {
          for (int k = 0; k < 3; ++k) r.diffuse[k][lane] *= weight, r.specular[k][lane] *= weight;
          r.visibility[lane] *= weight;
        }
      }
      #pragma omp simd
      for (int lane = 0; lane < W; ++lane) {
        for (int c = 0; c < 3; ++c) {
          const float sum = out.color[c][lane] + (r.diffuse[c][lane] + r.specular[c][lane]);
          out.color[c][lane] = active[lane] ? sum : out.color[c][lane];
        }
      }
    }
    if (out.lights) {  // the active lanes' entries
      LightLanes<W>& to = out.lights[l];
      #pragma omp simd
      for (int lane = 0; lane < W; ++lane) {
        const bool on = active[lane] != 0;
        for (int c = 0; c < 3; ++c) {
          to.diffuse[c][lane] = on ? r.diffuse[c][lane] : to.diffuse[c][lane];
          to.specular[c][lane] = on ? r.specular[c][lane] : to.specular[c][lane];
        }
        to.visibility[lane] = on ? r.visibility[lane] : to.visibility[lane];
        to.occluder[lane] = on ? r.occluder[lane] : to.occluder[lane];
        to.occluder_distance[lane] = on ? r.occluder_distance[lane] : to.occluder_distance[lane];
      }
    }
  }
}

}  // namespace PHONGRT_KERNELS
}  // namespace
}  // namespace phongrt
