// phongrt/surface.h — turns a hit (instance, triangle, barycentrics) into a SurfacePoint, in exactly one
// function: world position, geometric normal, interpolated and renormalised shading normal, uvs, and
// the triangle's world-space vertices (Gouraud and flat shading evaluate there). Packets keep their records
// as SurfaceLanes (structure of arrays); SurfacePoint is one record.
#pragma once

#include "phongrt/isa.h"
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

/// The surface records of up to kMaxLanes hits, one array per component (structure of arrays): what
/// make_surface_points fills and shading reads lane-parallel. Vectors are [component][lane], the triangle's
/// vertices [vertex][component][lane]; each field means what SurfacePoint's of the same name does.
struct SurfaceLanes {
  float position[3][kMaxLanes];
  float geometric_normal[3][kMaxLanes];
  float shading_normal[3][kMaxLanes];
  float barycentric[3][kMaxLanes];
  float uv[2][2][kMaxLanes];  ///< [set][u or v][lane]
  float vertex_position[3][3][kMaxLanes];
  float vertex_normal[3][3][kMaxLanes];
  uint32_t instance[kMaxLanes], mesh[kMaxLanes], primitive[kMaxLanes], material[kMaxLanes], object[kMaxLanes];
  int32_t back_face[kMaxLanes], flipped[kMaxLanes];  ///< 0 or 1

  /// One lane as a SurfacePoint, and back.
  SurfacePoint point(int lane) const;
  void set(int lane, const SurfacePoint& sp);

  Vec3 position_at(int lane) const { return {position[0][lane], position[1][lane], position[2][lane]}; }
  Vec3 geometric_normal_at(int lane) const {
    return {geometric_normal[0][lane], geometric_normal[1][lane], geometric_normal[2][lane]};
  }
  Vec3 shading_normal_at(int lane) const {
    return {shading_normal[0][lane], shading_normal[1][lane], shading_normal[2][lane]};
  }
};

/// Builds the surface records of the `lanes` (≤ kMaxLanes) hits of a packet into `out`. Every lane is written:
/// those whose `active` entry is 0 with a harmless unit triangle. `ray_direction` (any length) decides which
/// side is seen: double-sided materials turn their normals towards the viewer. The one implementation:
/// make_surface_point is its one-lane case.
void make_surface_points(const Scene& scene, int lanes, const int32_t* active, const uint32_t* instance,
                         const uint32_t* primitive, const Vec2* bary, const Vec3* ray_direction, SurfaceLanes& out);

/// make_surface_points() in the form `isa` (best_isa() above; the baseline where the CPU lacks `isa`): every form
/// writes the same bits. For tests and side-by-side measurements.
void make_surface_points(Isa isa, const Scene& scene, int lanes, const int32_t* active, const uint32_t* instance,
                         const uint32_t* primitive, const Vec2* bary, const Vec3* ray_direction, SurfaceLanes& out);

/// The surface record of one hit, into `sp`.
void make_surface_point(const Scene& scene, uint32_t instance, uint32_t primitive, Vec2 bary, Vec3 ray_direction,
                        SurfacePoint& sp);

inline SurfacePoint make_surface_point(const Scene& scene, uint32_t instance, uint32_t primitive, Vec2 bary,
                                       Vec3 ray_direction) {
  SurfacePoint sp;
  make_surface_point(scene, instance, primitive, bary, ray_direction, sp);
  return sp;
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

/// lifted_position() and shadow_offset() of the lanes [0, lanes) of `s`, lane-parallel: the one implementation
/// of both.
void shadow_starts(const SurfaceLanes& s, int lanes, float lifted[3][kMaxLanes], float offset[kMaxLanes]);

/// shadow_ray_origin() from a lane's lifted position, offset and geometric normal.
inline Vec3 shadow_ray_origin(Vec3 lifted, float offset, Vec3 geometric_normal, Vec3 to_light) {
  const float side = glm::dot(geometric_normal, to_light) >= 0.0f ? 1.0f : -1.0f;
  return lifted + (side * offset) * geometric_normal;
}

}  // namespace phongrt
