// test_util.h — small scene builders and image helpers shared by the tests.
#pragma once

#include "phongrt/accel.h"
#include "phongrt/render.h"
#include "phongrt/scene.h"

#include <glm/gtc/matrix_transform.hpp>

#include <cstdint>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

namespace phongrt::test {

/// A 2×1 RGBA PNG, 8 bits, written byte by byte for the tests (chunks and CRCs after the PNG specification):
/// texel 0 stores (255, 200, 100, 128), texel 1 (40, 80, 160, 0). PNG alpha is straight (not premultiplied).
inline const std::vector<uint8_t> kStraightAlphaPng = {
    0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52, 0x00, 0x00,
    0x00, 0x02, 0x00, 0x00, 0x00, 0x01, 0x08, 0x06, 0x00, 0x00, 0x00, 0xf4, 0x22, 0x7f, 0x8a, 0x00, 0x00, 0x00,
    0x11, 0x49, 0x44, 0x41, 0x54, 0x78, 0xda, 0x63, 0xf8, 0x7f, 0x22, 0xa5, 0x41, 0x23, 0x60, 0x01, 0x03, 0x00,
    0x15, 0x21, 0x03, 0xc4, 0xa0, 0xc5, 0x82, 0x1c, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42,
    0x60, 0x82};

/// A material with the given diffuse colour, specular colour and Blinn-Phong exponent.
inline Material plain_material(Color kd, Color ks = Color(0.0f), float shininess = 32.0f, bool double_sided = false) {
  Material m;
  m.base_color = m.diffuse = kd;
  m.specular = ks;
  m.shininess = shininess;
  m.shininess_model = ReflectionModel::blinn_phong;
  m.double_sided = double_sided;
  return m;
}

inline Light directional_light(Vec3 direction, float intensity = 1.0f, Color color = Color(1.0f)) {
  Light light;
  light.name = "sun";
  light.shape = DirectionalLight{glm::normalize(direction), 0.0f};
  light.intensity = intensity;
  light.color = color;
  return light;
}

inline Light point_light(Vec3 position, float intensity = 1.0f) {
  Light light;
  light.name = "point";
  light.shape = PointLight{position, 0.0f};
  light.intensity = intensity;
  return light;
}

/// An orthographic camera at `eye` looking along `forward`, half-extents (xmag, ymag).
inline Camera ortho_camera(Vec3 eye, Vec3 forward, Vec3 up, float xmag, float ymag) {
  Camera c = look_at(eye, eye + forward, up, 1.0f);
  c.projection = Projection::orthographic;
  c.xmag = xmag;
  c.ymag = ymag;
  return c;
}

/// Renders with the given options and returns the film.
inline Film render_scene(const Scene& scene, const Camera& camera, RenderOptions options,
                         AccelOptions accel_options = {}) {
  const Accel accel(scene, accel_options);
  return render(scene, accel, camera, options);
}

inline Color pixel(const Film& film, int x, int y) { return Color(film.beauty[film.index(x, y)]); }

template <typename T, typename A>
bool same_bits(const std::vector<T, A>& a, const std::vector<T, A>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

/// The layer of two films that differs first, bit for bit, or "" when none does.
inline std::string first_difference(const Film& a, const Film& b) {
  if (a.width != b.width || a.height != b.height || a.aovs.bits != b.aovs.bits || a.light_count != b.light_count) {
    return "size, layers or lights";
  }
  const std::pair<const char*, bool> layers[] = {
      {"beauty", same_bits(a.beauty, b.beauty)},
      {"ambient", same_bits(a.ambient, b.ambient)},
      {"emission", same_bits(a.emission, b.emission)},
      {"N", same_bits(a.normal, b.normal)},
      {"P", same_bits(a.position, b.position)},
      {"albedo", same_bits(a.albedo, b.albedo)},
      {"Z", same_bits(a.depth, b.depth)},
      {"object_id", same_bits(a.object_id, b.object_id)},
      {"primitive_id", same_bits(a.primitive_id, b.primitive_id)},
      {"material_id", same_bits(a.material_id, b.material_id)},
      {"light.diffuse", same_bits(a.light_diffuse, b.light_diffuse)},
      {"light.specular", same_bits(a.light_specular, b.light_specular)},
      {"light.visibility", same_bits(a.light_visibility, b.light_visibility)},
      {"light.occluder", same_bits(a.light_occluder, b.light_occluder)},
  };
  for (const auto& [name, same] : layers) {
    if (!same) return name;
  }
  return "";
}

}  // namespace phongrt::test
