// phongrt/scene.h — the in-memory scene every loader produces and every renderer reads: triangle meshes,
// their placements (instances), materials, textures, lights, cameras. Plain data; no file formats here.
#pragma once

#include "phongrt/camera.h"
#include "phongrt/light.h"
#include "phongrt/material.h"
#include "phongrt/math.h"

#include <cstdint>
#include <string>
#include <vector>

namespace phongrt {

/// The id of "nothing": no hit, no instance, background pixels, an unoccluded light.
inline constexpr uint32_t kNoId = 0xffffffffu;

/// An indexed triangle mesh in its own (object) space, with one material.
struct Mesh {
  std::string name;
  std::vector<Vec3> positions;
  std::vector<Vec3> normals;         ///< per vertex, or empty: shade with face normals
  std::vector<Vec2> uvs[2];          ///< TEXCOORD_0 and TEXCOORD_1, per vertex, or empty
  std::vector<uint32_t> indices;     ///< three per triangle
  uint32_t material = 0;             ///< index into Scene::materials
  /// Set by bake_single_instances when every normal is usable and already renormalised as a hit record would
  /// renormalise it: records on an untransformed instance then take the normals as they are, without renormalising
  /// each of a hit's three. Whoever changes `normals` afterwards clears it.
  bool unit_normals = false;

  size_t triangle_count() const { return indices.size() / 3; }
};

/// One placement of a mesh in the world. A mesh placed several times is stored once.
struct Instance {
  uint32_t mesh = 0;
  uint32_t object = 0;               ///< index into Scene::objects: what ids and names report
  Mat4 world_from_object{1.0f};
  Mat3 normal_from_object{1.0f};     ///< inverse-transpose of world_from_object's linear part
  bool flips_winding = false;        ///< negative determinant: front faces are clockwise in world space
  bool identity = true;              ///< world_from_object is the identity: the mesh is in world space
};

/// Makes an instance, deriving its normal matrix and winding from the transform.
Instance make_instance(uint32_t mesh, uint32_t object, const Mat4& world_from_object);

/// World-space axis-aligned bounds.
struct Bounds {
  Vec3 lower{kInfinity};
  Vec3 upper{-kInfinity};

  bool empty() const { return lower.x > upper.x; }
  void extend(Vec3 p) { lower = glm::min(lower, p); upper = glm::max(upper, p); }
  Vec3 center() const { return 0.5f * (lower + upper); }
  Vec3 extent() const { return upper - lower; }
};

struct Scene {
  std::vector<Mesh> meshes;
  std::vector<Instance> instances;
  std::vector<std::string> objects;  ///< object names, indexed by Instance::object (the object ids)
  std::vector<Material> materials;
  std::vector<Texture> textures;
  std::vector<Light> lights;
  std::vector<Camera> cameras;
  Color ambient{0.1f};               ///< ia, the ambient light
  Color background{0.0f};            ///< what camera rays that hit nothing see
  std::vector<std::string> warnings; ///< what the loader noticed and worked around
};

/// The mesh that instance `instance` places.
inline const Mesh& mesh_of(const Scene& scene, uint32_t instance) {
  return scene.meshes[scene.instances[instance].mesh];
}

/// Triangles in the world, counting every instance.
size_t triangle_count(const Scene& scene);

/// World bounds of every instance's vertices.
Bounds world_bounds(const Scene& scene);

/// Adds `mesh` placed once by `world_from_object`, as a new object named `object_name`.
/// Returns the instance index.
uint32_t add_mesh_object(Scene& scene, Mesh mesh, const Mat4& world_from_object, const std::string& object_name);

/// Moves every mesh placed exactly once into world space (positions, normals by the inverse-transpose,
/// winding reversed under a mirror) and gives its instance the identity: hits on such meshes need no
/// transforms. Also normalises every mesh's vertex normals, zeroing unusable ones (zero, NaN), which
/// shading then replaces by the face normal; a mesh left with no unusable normal and no transformed instance gets
/// them renormalised once more and Mesh::unit_normals set. Meshes placed several times stay shared, in object space.
/// Leaves room for one more position after each mesh's last (see has_embree_padding), and moves arrays of 4 MiB or
/// more to huge pages.
void bake_single_instances(Scene& scene);

/// Whether Embree may read the mesh's positions in place: it loads the last vertex with a 16-byte load, so
/// the allocation must extend at least one element past the last position.
inline bool has_embree_padding(const Mesh& mesh) { return mesh.positions.capacity() > mesh.positions.size(); }

/// Largest world coordinate accepted. Embree refuses rays beyond ±1.8e18, and float spacing there is
/// already 1e11; 1e15 keeps every ray, offset and bound valid with a wide margin.
inline constexpr float kMaxCoordinate = 1e15f;

/// Checks the scene's internal consistency (indices in range, sizes of per-vertex arrays, materials,
/// finite positions within ±kMaxCoordinate in the world, sane lights and cameras) and throws Error
/// naming `source` and the faulty element when it is broken.
void validate_scene(const Scene& scene, const std::string& source);

/// Checks one camera (finite rigid placement, field of view in (0, π), positive extents, znear < zfar).
void validate_camera(const Camera& camera, const std::string& source, const std::string& where);

}  // namespace phongrt
