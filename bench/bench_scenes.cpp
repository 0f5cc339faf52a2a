// bench_scenes.cpp — the procedural benchmark scenes.
#include "bench_scenes.h"

#include "phongrt/error.h"
#include "phongrt/scene_load.h"
#include "phongrt/shapes.h"

#include <glm/gtc/matrix_transform.hpp>

#include <cmath>

namespace phongrt::bench {
namespace {

Material material(Color kd, Color ks, float shininess) {
  Material m;
  m.base_color = m.diffuse = kd;
  m.specular = ks;
  m.shininess = shininess;
  return m;
}

// Height of the terrain: a few octaves of sines, deterministic and smooth, with its gradient.
float terrain_height(float x, float z, Vec2* gradient) {
  float h = 0.0f;
  Vec2 g(0.0f);
  float amplitude = 6.0f, frequency = 0.05f;
  for (int octave = 0; octave < 5; ++octave) {
    const float a = frequency * x + 1.7f * octave, b = frequency * z - 0.9f * octave;
    h += amplitude * std::sin(a) * std::cos(b);
    g += amplitude * frequency * Vec2(std::cos(a) * std::cos(b), -std::sin(a) * std::sin(b));
    amplitude *= 0.45f;
    frequency *= 2.1f;
  }
  if (gradient) *gradient = g;
  return h;
}

// A cylinder around +Y from y = 0 to `height`, capped on top, `segments` around, `rings` along.
Mesh make_pillar(float radius, float height, int segments, int rings) {
  Mesh mesh;
  mesh.name = "pillar";
  for (int r = 0; r <= rings; ++r) {
    for (int s = 0; s <= segments; ++s) {
      const float phi = 2.0f * kPi * s / segments;
      const Vec3 n(std::sin(phi), 0.0f, std::cos(phi));
      mesh.positions.push_back(radius * n + Vec3(0, height * r / rings, 0));
      mesh.normals.push_back(n);
    }
  }
  const auto at = [&](int r, int s) { return static_cast<uint32_t>(r * (segments + 1) + s); };
  for (int r = 0; r < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      mesh.indices.insert(mesh.indices.end(), {at(r, s), at(r, s + 1), at(r + 1, s), at(r + 1, s), at(r, s + 1),
                                               at(r + 1, s + 1)});
    }
  }
  return mesh;
}

}  // namespace

Scene make_terrain(size_t triangles) {
  Scene scene;
  scene.materials.push_back(material(Color(0.45f, 0.5f, 0.35f), Color(0.05f), 16));
  const int n = std::max(1, static_cast<int>(std::sqrt(static_cast<double>(triangles) / 2.0)));
  const float size = 200.0f;
  Mesh mesh;
  mesh.name = "terrain";
  mesh.positions.reserve(static_cast<size_t>(n + 1) * (n + 1));
  mesh.normals.reserve(mesh.positions.capacity());
  mesh.indices.reserve(static_cast<size_t>(n) * n * 6);
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      const float x = size * (static_cast<float>(i) / n - 0.5f), z = size * (static_cast<float>(j) / n - 0.5f);
      Vec2 g;
      const float y = terrain_height(x, z, &g);
      mesh.positions.emplace_back(x, y, z);
      mesh.normals.push_back(glm::normalize(Vec3(-g.x, 1.0f, -g.y)));
    }
  }
  const auto at = [&](int i, int j) { return static_cast<uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      mesh.indices.insert(mesh.indices.end(), {at(i, j), at(i, j + 1), at(i + 1, j), at(i + 1, j), at(i, j + 1),
                                               at(i + 1, j + 1)});
    }
  }
  add_mesh_object(scene, std::move(mesh), Mat4(1.0f), "terrain");
  Light sun;
  sun.name = "sun";
  sun.shape = DirectionalLight{glm::normalize(Vec3(0.5f, -0.6f, -0.4f)), 0.0f};
  scene.lights.push_back(sun);
  scene.cameras.push_back(look_at(Vec3(-60, 45, 90), Vec3(10, 0, -10), Vec3(0, 1, 0), glm::radians(50.0f)));
  scene.background = Color(0.5f, 0.6f, 0.8f);
  return scene;
}

Scene make_sphere_field(size_t triangles) {
  Scene scene;
  scene.materials.push_back(material(Color(0.7f), Color(0.05f), 8));
  scene.materials.push_back(material(Color(0.2f, 0.4f, 0.8f), Color(0.6f), 64));
  add_mesh_object(scene, make_plane(200, 200, 1), Mat4(1.0f), "ground");
  // Level-4 icospheres (5120 triangles each) on a square grid.
  const Mesh prototype = make_icosphere(4, 0.8f);
  const size_t count = std::max<size_t>(1, triangles / prototype.triangle_count());
  const int side = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(count))));
  size_t placed = 0;
  for (int j = 0; j < side && placed < count; ++j) {
    for (int i = 0; i < side && placed < count; ++i, ++placed) {
      Mesh sphere = prototype;  // a copy: every sphere is its own geometry
      sphere.material = 1;
      const Vec3 at(2.0f * (i - 0.5f * side), 0.8f, 2.0f * (j - 0.5f * side));
      add_mesh_object(scene, std::move(sphere), glm::translate(Mat4(1.0f), at), "sphere" + std::to_string(placed));
    }
  }
  Light sun;
  sun.name = "sun";
  sun.shape = DirectionalLight{glm::normalize(Vec3(0.4f, -1.0f, -0.3f)), 0.0f};
  scene.lights.push_back(sun);
  const float extent = static_cast<float>(side);
  scene.cameras.push_back(
      look_at(Vec3(0, 0.6f * extent + 3, 1.1f * extent + 4), Vec3(0, 0, 0), Vec3(0, 1, 0), glm::radians(50.0f)));
  return scene;
}

Scene make_pillared_hall(size_t triangles) {
  Scene scene;
  scene.materials.push_back(material(Color(0.75f, 0.72f, 0.65f), Color(0.05f), 8));
  scene.materials.push_back(material(Color(0.6f, 0.55f, 0.5f), Color(0.3f), 32));
  const float length = 60.0f, width = 30.0f, height = 10.0f;
  // The room: a box seen from inside, its faces turned inwards by a mirror (scale −1 flips winding).
  Mesh room = make_box(Vec3(width, height, length));
  for (Vec3& n : room.normals) n = -n;
  for (size_t t = 0; t < room.indices.size(); t += 3) std::swap(room.indices[t + 1], room.indices[t + 2]);
  add_mesh_object(scene, std::move(room), glm::translate(Mat4(1.0f), Vec3(0, height / 2, 0)), "room");
  // Pillars: 4 rows along the hall; tessellation chosen to spend the triangle budget.
  const int rows = 4, per_row = 12, pillars = rows * per_row;
  const size_t per_pillar = std::max<size_t>(64, triangles / pillars);
  const int segments = std::max(8, static_cast<int>(std::sqrt(per_pillar / 2.0)));
  const int rings = std::max(1, static_cast<int>(per_pillar / (2 * segments)));
  for (int r = 0; r < rows; ++r) {
    for (int p = 0; p < per_row; ++p) {
      Mesh pillar = make_pillar(0.6f, height, segments, rings);
      pillar.material = 1;
      const Vec3 at(width * ((r + 0.5f) / rows - 0.5f), 0.0f, length * ((p + 0.5f) / per_row - 0.5f));
      add_mesh_object(scene, std::move(pillar), glm::translate(Mat4(1.0f), at),
                      "pillar" + std::to_string(r * per_row + p));
    }
  }
  Light lamp;
  lamp.name = "lamp";
  lamp.shape = PointLight{Vec3(2.0f, height - 1.0f, -5.0f), 0.0f};
  scene.lights.push_back(lamp);
  scene.cameras.push_back(
      look_at(Vec3(-1.0f, 1.7f, length / 2 - 2.0f), Vec3(1.0f, 3.0f, -length / 2), Vec3(0, 1, 0), glm::radians(60.0f)));
  return scene;
}

Scene make_bench_scene(const std::string& kind, size_t triangles) {
  Scene scene;
  if (kind == "terrain") {
    scene = make_terrain(triangles);
  } else if (kind == "spheres") {
    scene = make_sphere_field(triangles);
  } else if (kind == "hall") {
    scene = make_pillared_hall(triangles);
  } else {
    throw Error("", "bench", "unknown benchmark scene '" + kind + "' (terrain, spheres, hall)");
  }
  bake_single_instances(scene);
  return scene;
}

size_t parse_triangle_count(const std::string& text, const std::string& option) {
  size_t used = 0;
  double value = -1.0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
  }
  const std::string suffix = used ? text.substr(used) : "?";
  const double scale = suffix == "k" ? 1e3 : suffix == "M" ? 1e6 : suffix.empty() ? 1.0 : -1.0;
  if (scale < 0 || !(value > 0) || value * scale > 1e9) {
    throw Error("", option, "bad triangle count '" + text + "' (e.g. 100k, 1M)");
  }
  return static_cast<size_t>(value * scale);
}

Scene make_file_scene(const std::string& path) {
  Scene scene = load_scene(path).scene;  // baked by the loader
  if (triangle_count(scene) == 0) throw Error(path, "bench", "the scene has no triangles to trace");
  if (scene.cameras.empty()) scene.cameras.push_back(auto_frame_camera(scene, 16.0f / 9.0f));
  scene.cameras.resize(1);
  scene.lights = {headlight(scene.cameras[0])};
  return scene;
}

Scene make_bench_scene(const std::string& spec, const std::string& option) {
  const size_t colon = spec.find(':');
  if (colon == std::string::npos) throw Error("", option, "expected KIND:COUNT or file:PATH, got '" + spec + "'");
  const std::string kind = spec.substr(0, colon), rest = spec.substr(colon + 1);
  if (kind == "file") return make_file_scene(rest);
  return make_bench_scene(kind, parse_triangle_count(rest, option));
}

}  // namespace phongrt::bench
