// phongrt/surface.h — turns a hit (instance, triangle, barycentrics) into a SurfacePoint, in exactly one
// function: world position, geometric normal, interpolated and renormalised shading normal, uvs, and
// the triangle's world-space vertices (Gouraud and flat shading evaluate there).
#pragma once

#include "phongrt/scene.h"

#include <cstdint>

namespace phongrt {

struct SurfacePoint {
  Vec3 position{0.0f};          ///< world, interpolated from the triangle's vertices
  Vec3 geometric_normal{0.0f};  ///< unit face normal on the front side (glTF winding, mirrors handled)
  Vec3 shading_normal{0.0f};    ///< unit barycentric blend of the vertex normals (or the face normal)
  Vec3 barycentric{1.0f, 0.0f, 0.0f};  ///< weights of vertices 0, 1, 2
  Vec2 uv[2]{};                 ///< TEXCOORD_0 and _1 (0 where the mesh has none)
  Vec3 vertex_position[3];      ///< world
  Vec3 vertex_normal[3];        ///< world, unit, on the same side as shading_normal
  uint32_t instance = 0, mesh = 0, primitive = 0, material = 0, object = 0;
  bool back_face = false;       ///< seen from behind the front side (and not flipped: single-sided)
  bool flipped = false;         ///< double-sided back face: normals were turned towards the viewer
};

/// Builds the surface record of a hit into `sp`. `ray_direction` (any length) decides which side is seen:
/// double-sided materials turn their normals towards the viewer. (Filling a caller's record, rather than
/// returning one, spares the render loop a copy that stalls on store forwarding.)
void make_surface_point(const Scene& scene, uint32_t instance, uint32_t primitive, Vec2 bary, Vec3 ray_direction,
                        SurfacePoint& sp);

inline SurfacePoint make_surface_point(const Scene& scene, uint32_t instance, uint32_t primitive, Vec2 bary,
                                       Vec3 ray_direction) {
  SurfacePoint sp;
  make_surface_point(scene, instance, primitive, bary, ray_direction, sp);
  return sp;
}

/// make_surface_point for the `lanes` (≤ 16) hits of a packet, skipping lanes whose `active` entry is 0 (the
/// one implementation: make_surface_point is its one-lane case); the normalisations run lane-parallel.
void make_surface_points(const Scene& scene, int lanes, const int32_t* active, const uint32_t* instance,
                         const uint32_t* primitive, const Vec2* bary, const Vec3* ray_direction, SurfacePoint* out);

/// Prefetches what make_surface_point will read for a hit: the triangle's indices (`stage` 0), then, once
/// those are loaded, its vertices (`stage` 1). Issuing these for every lane of a packet first lets the
/// lanes' cache misses overlap.
inline void prefetch_surface(const Scene& scene, uint32_t instance, uint32_t primitive, int stage) {
  const Mesh& mesh = scene.meshes[scene.instances[instance].mesh];
  const uint32_t* index = &mesh.indices[3 * static_cast<size_t>(primitive)];
  if (stage == 0) {
    __builtin_prefetch(index);
    return;
  }
  for (int i = 0; i < 3; ++i) {
    __builtin_prefetch(&mesh.positions[index[i]]);
    if (!mesh.normals.empty()) __builtin_prefetch(&mesh.normals[index[i]]);
  }
}

/// The material alpha (factor × base-colour texture alpha) at a hit: what alpha MASK tests.
float surface_alpha(const Scene& scene, const Instance& instance, uint32_t primitive, Vec2 bary);

/// Where a shadow ray towards `to_light` starts: the position moved off the surface along the geometric
/// normal on the light's side, by an offset proportional to the triangle's coordinate magnitude (float
/// rounding grows with it), after Hanika's shadow-terminator correction for smooth normals
/// ("Hacking the Shadow Terminator", Ray Tracing Gems II, 2021).
Vec3 shadow_ray_origin(const SurfacePoint& sp, Vec3 to_light);

/// Where shadow_ray_origin() starts before its offset: the position lifted onto the curved surface the vertex
/// normals describe (the terminator correction), or the position itself on a flat-shaded triangle.
Vec3 lifted_position(const SurfacePoint& sp);

/// The offset shadow_ray_origin() applies along the geometric normal.
float shadow_offset(const SurfacePoint& sp);

}  // namespace phongrt
