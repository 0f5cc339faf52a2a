// surface.cpp — hit → SurfacePoint, and shadow-ray origins.
#include "phongrt/surface.h"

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

}  // namespace

void make_surface_point(const Scene& scene, uint32_t instance_index, uint32_t primitive, Vec2 bary,
                        Vec3 ray_direction, SurfacePoint& sp) {
  const Instance& instance = scene.instances[instance_index];
  const Mesh& mesh = scene.meshes[instance.mesh];
  uint32_t v[3];
  triangle_vertices(mesh, primitive, v);
  const Vec3 b(1.0f - bary.x - bary.y, bary.x, bary.y);
  // Everything is computed in named locals (no arrays filled in loops) and stored once: reading back
  // vectors written piecemeal stalls on store forwarding (measured: 12% of this function's time).

  // World-space vertices and position (interpolated, not t along the ray: it lies on the triangle).
  Vec3 p0 = mesh.positions[v[0]], p1 = mesh.positions[v[1]], p2 = mesh.positions[v[2]];
  if (!instance.identity) {
    p0 = transform_point(instance.world_from_object, p0);
    p1 = transform_point(instance.world_from_object, p1);
    p2 = transform_point(instance.world_from_object, p2);
  }
  const Vec3 position = b.x * p0 + b.y * p1 + b.z * p2;

  // Face normal from the counter-clockwise winding; a mirroring transform reverses the winding.
  Vec3 face = glm::cross(p1 - p0, p2 - p0);
  if (instance.flips_winding) face = -face;
  Vec3 ng = safe_normalize(face, Vec3(0.0f, 1.0f, 0.0f));

  // Shading normal: the inverse-transpose transforms each vertex normal; blend, then renormalise.
  // Unusable normals (zero, NaN) fall back to the face normal.
  Vec3 n0 = ng, n1 = ng, n2 = ng;
  Vec3 shading = ng;
  if (!mesh.normals.empty()) {
    Vec3 raw0 = mesh.normals[v[0]], raw1 = mesh.normals[v[1]], raw2 = mesh.normals[v[2]];
    if (!instance.identity) {
      raw0 = instance.normal_from_object * raw0;
      raw1 = instance.normal_from_object * raw1;
      raw2 = instance.normal_from_object * raw2;
    }
    n0 = safe_normalize(raw0, ng);
    n1 = safe_normalize(raw1, ng);
    n2 = safe_normalize(raw2, ng);
    shading = safe_normalize(b.x * n0 + b.y * n1 + b.z * n2, ng);
  }

  // Which side the viewer sees; double-sided materials turn every normal towards the viewer.
  bool back_face = glm::dot(ng, ray_direction) > 0.0f;
  const bool flip = back_face && scene.materials[mesh.material].double_sided;
  if (flip) {
    ng = -ng;
    shading = -shading;
    n0 = -n0, n1 = -n1, n2 = -n2;
    back_face = false;
  }

  sp.position = position;
  sp.geometric_normal = ng;
  sp.shading_normal = shading;
  sp.barycentric = b;
  for (int set = 0; set < 2; ++set) sp.uv[set] = interpolate_uv(mesh.uvs[set], v, b);
  sp.vertex_position[0] = p0, sp.vertex_position[1] = p1, sp.vertex_position[2] = p2;
  sp.vertex_normal[0] = n0, sp.vertex_normal[1] = n1, sp.vertex_normal[2] = n2;
  sp.instance = instance_index;
  sp.mesh = instance.mesh;
  sp.primitive = primitive;
  sp.material = mesh.material;
  sp.object = instance.object;
  sp.back_face = back_face;
  sp.flipped = flip;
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

Vec3 shadow_ray_origin(const SurfacePoint& sp, Vec3 to_light) {
  // Terminator fix: lift P onto the curved surface the vertex normals describe — the blend of P's
  // projections onto each vertex's tangent plane, taken only where P lies below that plane.
  Vec3 p = sp.position;
  if (sp.shading_normal != sp.geometric_normal) {
    Vec3 lifted(0.0f);
    for (int i = 0; i < 3; ++i) {
      const Vec3 n = sp.vertex_normal[i];
      const float below = std::min(0.0f, glm::dot(sp.position - sp.vertex_position[i], n));
      lifted += sp.barycentric[i] * (sp.position - below * n);
    }
    // Lifting only helps on the side the smooth normals face; never move to the far side.
    if (glm::dot(lifted - sp.position, sp.geometric_normal) > 0.0f) p = lifted;
  }
  const float side = glm::dot(sp.geometric_normal, to_light) >= 0.0f ? 1.0f : -1.0f;
  return p + (side * shadow_offset(sp)) * sp.geometric_normal;
}

}  // namespace phongrt
