// surface.cpp — hit → SurfacePoint, and shadow-ray origins.
#include "phongrt/surface.h"

#include <limits>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

namespace phongrt {
namespace {

// Relative size of the offset off the surface. Interpolating a position and Embree's intersection
// test each err by a few ulps of the coordinates (2^-23 relative); 2^-15 ≈ 3e-5 clears them with a
// margin of ~256 ulps yet stays invisible (0.3 mm at 10 m, 3 cm at 1 km).
constexpr float kRelativeShadowOffset = 0x1.0p-15f;

void triangle_vertices(const Mesh& mesh, uint32_t primitive, uint32_t v[3]) {
  const size_t base = 3 * static_cast<size_t>(primitive);
  v[0] = mesh.indices[base], v[1] = mesh.indices[base + 1], v[2] = mesh.indices[base + 2];
}

Vec2 interpolate_uv(const std::vector<Vec2>& uvs, const uint32_t v[3], Vec3 b) {
  if (uvs.empty()) return Vec2(0.0f);
  return b.x * uvs[v[0]] + b.y * uvs[v[1]] + b.z * uvs[v[2]];
}

// safe_normalize() of the lanes' vectors (x, y, z), with the fallback (fx, fy, fz), in place, four lanes per
// SSE instruction (SSE2 is part of x86-64). Square root and division are correctly rounded in either form,
// so the lanes get exactly the bits of the scalar function.
void safe_normalize_lanes(float* x, float* y, float* z, const float* fx, const float* fy, const float* fz) {
#if defined(__SSE2__)
  const __m128 tiny = _mm_set1_ps(1e-30f), largest = _mm_set1_ps(std::numeric_limits<float>::max());
  const __m128 one = _mm_set1_ps(1.0f);
  for (int i = 0; i < kMaxLanes; i += 4) {
    const __m128 vx = _mm_loadu_ps(x + i), vy = _mm_loadu_ps(y + i), vz = _mm_loadu_ps(z + i);
    const __m128 len2 = _mm_add_ps(_mm_add_ps(_mm_mul_ps(vx, vx), _mm_mul_ps(vy, vy)), _mm_mul_ps(vz, vz));
    // Usable: > tiny and finite (NaN fails both compares).
    const __m128 usable = _mm_and_ps(_mm_cmpgt_ps(len2, tiny), _mm_cmple_ps(len2, largest));
    const __m128 scale = _mm_div_ps(one, _mm_sqrt_ps(len2));
    const auto select = [&](__m128 v, const float* fallback) {
      return _mm_or_ps(_mm_and_ps(usable, _mm_mul_ps(v, scale)), _mm_andnot_ps(usable, _mm_loadu_ps(fallback + i)));
    };
    _mm_storeu_ps(x + i, select(vx, fx));
    _mm_storeu_ps(y + i, select(vy, fy));
    _mm_storeu_ps(z + i, select(vz, fz));
  }
#else
  for (int i = 0; i < kMaxLanes; ++i) {
    const Vec3 r = safe_normalize(Vec3(x[i], y[i], z[i]), Vec3(fx[i], fy[i], fz[i]));
    x[i] = r.x, y[i] = r.y, z[i] = r.z;
  }
#endif
}

}  // namespace

void make_surface_points(const Scene& scene, int lanes, const int32_t* active, const uint32_t* instance_index,
                         const uint32_t* primitive, const Vec2* bary, const Vec3* ray_direction, SurfacePoint* out) {
  // Gather, lane by lane: the triangles' world-space vertices and normals, as arrays of components.
  // Inactive lanes hold a harmless unit triangle and are never written back.
  lanes = std::clamp(lanes, 0, kMaxLanes);  // the lane arrays' size
  float p[3][3][kMaxLanes], n[3][3][kMaxLanes], b[3][kMaxLanes], dir[3][kMaxLanes];
  bool has_normals[kMaxLanes], flips[kMaxLanes], double_sided[kMaxLanes];
  uint32_t v[kMaxLanes][3];
  for (int i = 0; i < kMaxLanes; ++i) {
    Vec3 pv[3] = {Vec3(0.0f), Vec3(1.0f, 0.0f, 0.0f), Vec3(0.0f, 1.0f, 0.0f)}, nv[3] = {Vec3(0.0f), Vec3(0.0f), Vec3(0.0f)};
    Vec3 bi(1.0f, 0.0f, 0.0f), d(0.0f, 0.0f, -1.0f);
    has_normals[i] = flips[i] = double_sided[i] = false;
    if (i < lanes && active[i]) {
      const Instance& instance = scene.instances[instance_index[i]];
      const Mesh& mesh = scene.meshes[instance.mesh];
      triangle_vertices(mesh, primitive[i], v[i]);
      for (int k = 0; k < 3; ++k) pv[k] = mesh.positions[v[i][k]];
      if (!instance.identity) {
        for (Vec3& pk : pv) pk = transform_point(instance.world_from_object, pk);
      }
      has_normals[i] = !mesh.normals.empty();
      if (has_normals[i]) {
        for (int k = 0; k < 3; ++k) nv[k] = mesh.normals[v[i][k]];
        if (!instance.identity) {
          for (Vec3& nk : nv) nk = instance.normal_from_object * nk;
        }
      }
      flips[i] = instance.flips_winding;
      double_sided[i] = scene.materials[mesh.material].double_sided;
      bi = Vec3(1.0f - bary[i].x - bary[i].y, bary[i].x, bary[i].y);
      d = ray_direction[i];
    }
    for (int k = 0; k < 3; ++k) {
      for (int c = 0; c < 3; ++c) {
        p[k][c][i] = pv[k][c];
        n[k][c][i] = nv[k][c];
      }
      b[k][i] = bi[k];
      dir[k][i] = d[k];
    }
  }

  // Position (interpolated, not t along the ray: it lies on the triangle) and the face normal from the
  // counter-clockwise winding; a mirroring transform reverses the winding.
  float pos[3][kMaxLanes], ng[3][kMaxLanes], up[3][kMaxLanes];
  for (int i = 0; i < kMaxLanes; ++i) {
    for (int c = 0; c < 3; ++c) pos[c][i] = b[0][i] * p[0][c][i] + b[1][i] * p[1][c][i] + b[2][i] * p[2][c][i];
    const float e1x = p[1][0][i] - p[0][0][i], e1y = p[1][1][i] - p[0][1][i], e1z = p[1][2][i] - p[0][2][i];
    const float e2x = p[2][0][i] - p[0][0][i], e2y = p[2][1][i] - p[0][1][i], e2z = p[2][2][i] - p[0][2][i];
    const float sign = flips[i] ? -1.0f : 1.0f;  // negation by a sign multiply: exact
    ng[0][i] = sign * (e1y * e2z - e2y * e1z);  // glm::cross's formula
    ng[1][i] = sign * (e1z * e2x - e2z * e1x);
    ng[2][i] = sign * (e1x * e2y - e2x * e1y);
    up[0][i] = 0.0f, up[1][i] = 1.0f, up[2][i] = 0.0f;
  }
  safe_normalize_lanes(ng[0], ng[1], ng[2], up[0], up[1], up[2]);

  // Shading normal: each vertex normal renormalised (face normal where unusable or absent), blended, renormalised.
  float shading[3][kMaxLanes];
  for (int k = 0; k < 3; ++k) safe_normalize_lanes(n[k][0], n[k][1], n[k][2], ng[0], ng[1], ng[2]);
  for (int i = 0; i < kMaxLanes; ++i) {
    for (int c = 0; c < 3; ++c) {
      shading[c][i] = b[0][i] * n[0][c][i] + b[1][i] * n[1][c][i] + b[2][i] * n[2][c][i];
    }
  }
  safe_normalize_lanes(shading[0], shading[1], shading[2], ng[0], ng[1], ng[2]);
  for (int i = 0; i < kMaxLanes; ++i) {
    if (has_normals[i]) continue;
    for (int c = 0; c < 3; ++c) shading[c][i] = n[0][c][i] = n[1][c][i] = n[2][c][i] = ng[c][i];
  }

  // Which side the viewer sees; double-sided materials turn every normal towards the viewer. Scatter.
  for (int i = 0; i < lanes; ++i) {
    if (!active[i]) continue;
    const Instance& instance = scene.instances[instance_index[i]];
    const Mesh& mesh = scene.meshes[instance.mesh];
    Vec3 g(ng[0][i], ng[1][i], ng[2][i]);
    bool back_face = glm::dot(g, Vec3(dir[0][i], dir[1][i], dir[2][i])) > 0.0f;
    const bool flip = back_face && double_sided[i];
    const float sign = flip ? -1.0f : 1.0f;
    if (flip) back_face = false;
    SurfacePoint& sp = out[i];
    sp.position = Vec3(pos[0][i], pos[1][i], pos[2][i]);
    sp.geometric_normal = sign * g;
    sp.shading_normal = sign * Vec3(shading[0][i], shading[1][i], shading[2][i]);
    sp.barycentric = Vec3(b[0][i], b[1][i], b[2][i]);
    for (int set = 0; set < 2; ++set) sp.uv[set] = interpolate_uv(mesh.uvs[set], v[i], sp.barycentric);
    for (int k = 0; k < 3; ++k) {
      sp.vertex_position[k] = Vec3(p[k][0][i], p[k][1][i], p[k][2][i]);
      sp.vertex_normal[k] = sign * Vec3(n[k][0][i], n[k][1][i], n[k][2][i]);
    }
    sp.instance = instance_index[i];
    sp.mesh = instance.mesh;
    sp.primitive = primitive[i];
    sp.material = mesh.material;
    sp.object = instance.object;
    sp.back_face = back_face;
    sp.flipped = flip;
  }
}

void make_surface_point(const Scene& scene, uint32_t instance, uint32_t primitive, Vec2 bary, Vec3 ray_direction,
                        SurfacePoint& sp) {
  const int32_t active = -1;
  make_surface_points(scene, 1, &active, &instance, &primitive, &bary, &ray_direction, &sp);
}

float surface_alpha(const Scene& scene, const Instance& instance, uint32_t primitive, Vec2 bary) {
  const Mesh& mesh = scene.meshes[instance.mesh];
  const Material& material = scene.materials[mesh.material];
  float alpha = material.alpha;
  if (const TextureRef& ref = material.base_color_texture; ref.valid()) {
    uint32_t v[3];
    triangle_vertices(mesh, primitive, v);
    const Vec2 uv = interpolate_uv(mesh.uvs[ref.texcoord & 1], v, Vec3(1.0f - bary.x - bary.y, bary.x, bary.y));
    alpha *= sample_texture(scene.textures[ref.texture], ref, uv).a;
  }
  return alpha;
}

float shadow_offset(const SurfacePoint& sp) {
  const float magnitude = std::max({max_abs_component(sp.vertex_position[0]), max_abs_component(sp.vertex_position[1]),
                                    max_abs_component(sp.vertex_position[2])});
  // The floor keeps a triangle at the origin (magnitude ≈ 0 and denormal ulps) off its own plane.
  return std::max(magnitude * kRelativeShadowOffset, 1e-30f);
}

Vec3 lifted_position(const SurfacePoint& sp) {
  // Terminator fix: lift P onto the curved surface the vertex normals describe — the blend of P's
  // projections onto each vertex's tangent plane, taken only where P lies below that plane.
  if (sp.shading_normal == sp.geometric_normal) return sp.position;
  Vec3 lifted(0.0f);
  for (int i = 0; i < 3; ++i) {
    const Vec3 n = sp.vertex_normal[i];
    const float below = std::min(0.0f, glm::dot(sp.position - sp.vertex_position[i], n));
    lifted += sp.barycentric[i] * (sp.position - below * n);
  }
  // Lifting only helps on the side the smooth normals face; never move to the far side.
  return glm::dot(lifted - sp.position, sp.geometric_normal) > 0.0f ? lifted : sp.position;
}

Vec3 shadow_ray_origin(const SurfacePoint& sp, Vec3 to_light) {
  const float side = glm::dot(sp.geometric_normal, to_light) >= 0.0f ? 1.0f : -1.0f;
  return lifted_position(sp) + (side * shadow_offset(sp)) * sp.geometric_normal;
}

}  // namespace phongrt
