// scene.cpp — scene bookkeeping: instances, counts, bounds and a consistency check.
#include "phongrt/scene.h"

#include "phongrt/error.h"
#include "huge_pages.h"

#include <algorithm>
#include <cmath>
#include <type_traits>
#include <utility>

namespace phongrt {

Instance make_instance(uint32_t mesh, uint32_t object, const Mat4& world_from_object) {
  Instance instance;
  instance.mesh = mesh;
  instance.object = object;
  instance.world_from_object = world_from_object;
  instance.normal_from_object = normal_matrix(world_from_object);
  instance.flips_winding = glm::determinant(Mat3(world_from_object)) < 0.0f;
  instance.identity = world_from_object == Mat4(1.0f);
  return instance;
}

void bake_single_instances(Scene& scene) {
  std::vector<uint32_t> uses(scene.meshes.size(), 0);
  for (const Instance& instance : scene.instances) ++uses[instance.mesh];
  for (Mesh& mesh : scene.meshes) {
    if (!mesh.unit_normals) {  // (set: baked before, and left as they were)
      for (Vec3& n : mesh.normals) n = safe_normalize(n, Vec3(0.0f));
    }
    move_to_huge_pages(mesh.positions, mesh.positions.size() + 1);  // the accel shares them: has_embree_padding
    move_to_huge_pages(mesh.normals);
    move_to_huge_pages(mesh.indices);
    for (std::vector<Vec2>& uvs : mesh.uvs) move_to_huge_pages(uvs);
  }
  for (Instance& instance : scene.instances) {
    if (instance.identity || uses[instance.mesh] != 1) continue;
    Mesh& mesh = scene.meshes[instance.mesh];
    for (Vec3& p : mesh.positions) p = transform_point(instance.world_from_object, p);
    for (Vec3& n : mesh.normals) n = safe_normalize(instance.normal_from_object * n, Vec3(0.0f));
    mesh.unit_normals = false;
    if (instance.flips_winding) {
      for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) std::swap(mesh.indices[t + 1], mesh.indices[t + 2]);
    }
    instance = make_instance(instance.mesh, instance.object, Mat4(1.0f));
  }
  // A hit record renormalises each vertex normal (falling back to the face normal where it is unusable). Where no
  // normal of a mesh is unusable, that is done here once per vertex instead: stored as the record would make it,
  // the same bits reach shading without the record's three square roots and divisions. Not for a mesh that a
  // transformed instance places: its hits transform the stored normal first, and renormalising it here would
  // change their bits.
  std::vector<bool> transformed(scene.meshes.size(), false);
  for (const Instance& instance : scene.instances) {
    if (!instance.identity) transformed[instance.mesh] = true;
  }
  for (size_t m = 0; m < scene.meshes.size(); ++m) {
    Mesh& mesh = scene.meshes[m];
    if (mesh.unit_normals || transformed[m]) continue;
    const auto usable = [](Vec3 n) {
      const float len2 = glm::dot(n, n);
      return len2 > 1e-30f && std::isfinite(len2);
    };
    mesh.unit_normals = !mesh.normals.empty() && std::all_of(mesh.normals.begin(), mesh.normals.end(), usable);
    if (!mesh.unit_normals) continue;
    for (Vec3& n : mesh.normals) n = safe_normalize(n, n);
  }
}

size_t triangle_count(const Scene& scene) {
  size_t count = 0;
  for (const Instance& instance : scene.instances) count += scene.meshes[instance.mesh].triangle_count();
  return count;
}

Bounds world_bounds(const Scene& scene) {
  Bounds bounds;
  for (const Instance& instance : scene.instances) {
    for (const Vec3& p : scene.meshes[instance.mesh].positions) {
      bounds.extend(transform_point(instance.world_from_object, p));
    }
  }
  return bounds;
}

uint32_t add_mesh_object(Scene& scene, Mesh mesh, const Mat4& world_from_object, const std::string& object_name) {
  const auto mesh_index = static_cast<uint32_t>(scene.meshes.size());
  const auto object_index = static_cast<uint32_t>(scene.objects.size());
  scene.meshes.push_back(std::move(mesh));
  scene.objects.push_back(object_name);
  scene.instances.push_back(make_instance(mesh_index, object_index, world_from_object));
  return static_cast<uint32_t>(scene.instances.size() - 1);
}

void validate_scene(const Scene& scene, const std::string& source) {
  for (size_t m = 0; m < scene.meshes.size(); ++m) {
    const Mesh& mesh = scene.meshes[m];
    const std::string where = "mesh " + std::to_string(m) + (mesh.name.empty() ? "" : " '" + mesh.name + "'");
    const size_t vertex_count = mesh.positions.size();
    if (mesh.indices.size() % 3 != 0) throw Error(source, where, "index count is not a multiple of 3");
    for (uint32_t index : mesh.indices) {
      if (index >= vertex_count) {
        throw Error(source, where, "vertex index " + std::to_string(index) + " out of range (" +
                                       std::to_string(vertex_count) + " vertices)");
      }
    }
    if (!mesh.normals.empty() && mesh.normals.size() != vertex_count) {
      throw Error(source, where, "normal count differs from vertex count");
    }
    for (const auto& uvs : mesh.uvs) {
      if (!uvs.empty() && uvs.size() != vertex_count) throw Error(source, where, "uv count differs from vertex count");
    }
    for (size_t v = 0; v < vertex_count; ++v) {
      if (!is_finite(mesh.positions[v])) {
        throw Error(source, where, "vertex " + std::to_string(v) + " has a non-finite position");
      }
    }
    if (mesh.material >= scene.materials.size()) throw Error(source, where, "material index out of range");
  }
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& instance = scene.instances[i];
    if (instance.mesh >= scene.meshes.size() || instance.object >= scene.objects.size()) {
      throw Error(source, "instance " + std::to_string(i), "mesh or object index out of range");
    }
  }
  for (size_t t = 0; t < scene.textures.size(); ++t) {
    const Texture& texture = scene.textures[t];
    if (texture.texels.size() != static_cast<size_t>(texture.width) * static_cast<size_t>(texture.height) ||
        texture.width <= 0 || texture.height <= 0) {
      throw Error(source, "texture " + std::to_string(t), "texel count does not match its size");
    }
  }
  for (size_t m = 0; m < scene.materials.size(); ++m) {
    for (const TextureRef* ref : scene.materials[m].texture_refs()) {
      if (ref->texture >= static_cast<int>(scene.textures.size()) || ref->texcoord < 0 || ref->texcoord > 1) {
        throw Error(source, "material " + std::to_string(m), "texture reference out of range");
      }
    }
  }
  // World placement: every vertex of every instance within ±kMaxCoordinate.
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& instance = scene.instances[i];
    for (const Vec3& p : scene.meshes[instance.mesh].positions) {
      const Vec3 world = instance.identity ? p : transform_point(instance.world_from_object, p);
      if (!is_finite(world) || max_abs_component(world) > kMaxCoordinate) {
        throw Error(source, "instance " + std::to_string(i) + " '" + scene.objects[instance.object] + "'",
                    "a vertex lies beyond ±1e15 in the world (or is not finite)");
      }
    }
  }
  for (size_t l = 0; l < scene.lights.size(); ++l) {
    const Light& light = scene.lights[l];
    const std::string where = "light " + std::to_string(l) + (light.name.empty() ? "" : " '" + light.name + "'");
    const auto check_point = [&](Vec3 p, const char* what) {
      if (!is_finite(p) || max_abs_component(p) > kMaxCoordinate) throw Error(source, where, std::string(what) + " is out of range");
    };
    const auto check_direction = [&](Vec3 d, const char* what) {
      if (!is_finite(d) || !(glm::dot(d, d) > 0.0f)) throw Error(source, where, std::string(what) + " is not a direction");
    };
    const auto check_length = [&](float x, const char* what) {
      if (!std::isfinite(x) || x < 0.0f || x > kMaxCoordinate) throw Error(source, where, std::string(what) + " is out of range");
    };
    if (!is_finite(light.color) || light.color.r < 0 || light.color.g < 0 || light.color.b < 0 ||
        !std::isfinite(light.intensity) || light.intensity < 0) {
      throw Error(source, where, "colour and intensity must be finite and not negative");
    }
    check_length(light.range, "range");
    if (light.shadow_samples < 1 || light.shadow_samples > 4096) throw Error(source, where, "shadow samples must be in 1..4096");
    std::visit(
        [&](const auto& s) {
          using T = std::decay_t<decltype(s)>;
          if constexpr (std::is_same_v<T, PointLight>) {
            check_point(s.position, "position"), check_length(s.radius, "radius");
          } else if constexpr (std::is_same_v<T, DirectionalLight>) {
            check_direction(s.direction, "direction");
            if (!(s.angular_diameter_radians >= 0.0f && s.angular_diameter_radians < kPi)) {
              throw Error(source, where, "angular diameter out of range");
            }
          } else if constexpr (std::is_same_v<T, SpotLight>) {
            check_point(s.position, "position"), check_direction(s.direction, "direction");
            if (!(s.inner_cone_radians >= 0.0f && s.inner_cone_radians <= s.outer_cone_radians &&
                  s.outer_cone_radians <= kPi / 2.0f)) {
              throw Error(source, where, "cone angles must satisfy 0 <= inner <= outer <= 90 degrees");
            }
          } else if constexpr (std::is_same_v<T, DiskLight>) {
            check_point(s.position, "position"), check_direction(s.normal, "normal"), check_length(s.radius, "radius");
          } else {
            check_point(s.corner, "corner"), check_point(s.edge1, "edge1"), check_point(s.edge2, "edge2");
          }
        },
        light.shape);
  }
  for (size_t c = 0; c < scene.cameras.size(); ++c) validate_camera(scene.cameras[c], source, "camera " + std::to_string(c));
}

void validate_camera(const Camera& camera, const std::string& source, const std::string& where) {
  const Mat4& m = camera.world_from_camera;
  for (int i = 0; i < 4; ++i) {
    // A camera may stand farther out than geometry (auto-framing a vast scene): up to 100·kMaxCoordinate.
    if (!is_finite(Vec3(m[i])) || (i == 3 && max_abs_component(Vec3(m[3])) > 100.0f * kMaxCoordinate)) {
      throw Error(source, where, "its placement is not finite or lies beyond ±1e17");
    }
  }
  if (!(glm::length(Vec3(m[2])) > 0.0f)) throw Error(source, where, "it has no view direction");
  if (camera.projection == Projection::perspective && !(camera.yfov_radians > 0.0f && camera.yfov_radians < kPi)) {
    throw Error(source, where, "the vertical field of view must be in (0, 180) degrees");
  }
  if (camera.projection == Projection::orthographic &&
      !(camera.xmag > 0.0f && camera.ymag > 0.0f && camera.xmag <= kMaxCoordinate && camera.ymag <= kMaxCoordinate)) {
    throw Error(source, where, "xmag and ymag must be positive");
  }
  if (camera.aspect && !(*camera.aspect > 0.0f && *camera.aspect < 1e6f)) throw Error(source, where, "bad aspect ratio");
  if (!(camera.znear >= 0.0f && camera.znear < camera.zfar && camera.znear <= kMaxCoordinate)) {
    throw Error(source, where, "znear must be >= 0 and below zfar");
  }
}

}  // namespace phongrt
