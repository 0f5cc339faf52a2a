// shade_packet's material terms: a packet on one textured material is evaluated every lane at once, and must shade
// exactly as the lane-by-lane path (evaluate_material, reflection_params, ambient_reflection) shades the same lanes.
#include "phongrt/shading.h"

#include <gtest/gtest.h>

#include <cstring>

namespace phongrt {
namespace {

Texture random_texture(int width, int height, uint32_t& state) {
  Texture t;
  t.width = width;
  t.height = height;
  const auto next = [&] {
    state = state * 1664525u + 1013904223u;
    return static_cast<float>(state >> 8) / 16777216.0f;
  };
  for (int i = 0; i < width * height; ++i) t.texels.emplace_back(next(), next(), next(), next());
  return t;
}

// Materials 0 and 1 are the same textured material (base colour, metallic-roughness and emission textures, each
// read its own way); two lights, no shadows (nothing is traced, so no Accel is needed).
Scene textured_scene(bool own_ambient, std::optional<ReflectionModel> forced_model) {
  Scene scene;
  uint32_t state = 99u;
  scene.textures = {random_texture(5, 3, state), random_texture(4, 4, state), random_texture(2, 7, state)};
  Material m;
  m.base_color = Color(0.9f, 0.7f, 0.5f);
  m.diffuse = Color(0.6f, 0.5f, 0.4f);
  m.specular = Color(0.04f, 0.05f, 0.06f);
  m.specular_tint = Color(0.3f, 0.2f, 0.1f);
  m.emission = Color(0.2f, 0.1f, 0.05f);
  if (own_ambient) m.ambient = Color(0.3f, 0.2f, 0.1f);
  m.model = forced_model;
  m.base_color_texture.texture = 0;
  m.base_color_texture.uv_transform = Mat3(Vec3(1.5f, 0.0f, 0.0f), Vec3(0.0f, 2.0f, 0.0f), Vec3(0.1f, -0.2f, 1.0f));
  m.metallic_roughness.texture.texture = 1;
  m.metallic_roughness.texture.texcoord = 1;
  m.metallic_roughness.texture.wrap_s = WrapMode::mirrored_repeat;
  m.metallic_roughness.metallic = 0.7f;
  m.metallic_roughness.roughness = 0.9f;
  m.emission_texture.texture = 2;
  m.emission_texture.wrap_t = WrapMode::clamp_to_edge;
  m.emission_texture.filter = TextureFilter::nearest;
  scene.materials = {m, m};
  Light point;
  point.shape = PointLight{Vec3(1.0f, 2.0f, 3.0f)};
  point.intensity = 5.0f;
  Light sun;
  sun.shape = DirectionalLight{glm::normalize(Vec3(-0.3f, -1.0f, -0.5f))};
  sun.color = Color(1.0f, 0.9f, 0.8f);
  scene.lights = {point, sun};
  scene.ambient = Color(0.2f, 0.25f, 0.3f);
  return scene;
}

// A packet of `W` lanes on the plane z = 0 facing +z, at scattered points and uvs (some outside [0, 1]), lane 3
// inactive; every lane on `material`.
template <int W>
ShadingBatch<W> packet_on(uint32_t material) {
  ShadingBatch<W> batch{};
  for (int lane = 0; lane < W; ++lane) {
    batch.active.lanes[lane] = lane == 3 ? 0 : 1;
    SurfaceLanes& s = batch.surface;
    const float x = 0.37f * static_cast<float>(lane) - 2.0f, y = 0.21f * static_cast<float>(lane * lane % 7) - 0.5f;
    const Vec3 p(x, y, 0.0f);
    for (int v = 0; v < 3; ++v) {
      const Vec3 corner = p + Vec3(v == 1 ? 0.2f : 0.0f, v == 2 ? 0.2f : 0.0f, 0.0f);
      for (int c = 0; c < 3; ++c) {
        s.vertex_position[v][c][lane] = corner[c];
        s.vertex_normal[v][c][lane] = c == 2 ? 1.0f : 0.0f;
      }
      s.barycentric[v][lane] = 1.0f / 3.0f;
    }
    for (int c = 0; c < 3; ++c) {
      s.position[c][lane] = p[c];
      s.geometric_normal[c][lane] = s.shading_normal[c][lane] = c == 2 ? 1.0f : 0.0f;
    }
    s.uv[0][0][lane] = 0.43f * static_cast<float>(lane) - 1.7f;
    s.uv[0][1][lane] = 0.11f * static_cast<float>(lane * 5 % 9) - 0.3f;
    s.uv[1][0][lane] = 2.9f - 0.29f * static_cast<float>(lane);
    s.uv[1][1][lane] = 0.07f * static_cast<float>(lane * 3 % 11);
    s.material[lane] = material;
    batch.pixel_x[lane] = static_cast<uint32_t>(lane);
  }
  return batch;
}

template <int W>
void expect_same_lanes(const ShadingContext& context, const std::string& what) {
  // All lanes on material 0: the every-lane-at-once path. Lane 0 on material 1 (the same material): the packet is
  // no longer on one material, so every lane is evaluated alone.
  const ShadingBatch<W> one = packet_on<W>(0);
  ShadingBatch<W> mixed = packet_on<W>(0);
  mixed.surface.material[0] = 1;
  LightLanes<W> lights_one[2], lights_mixed[2];
  ShadedBatch<W> a{}, b{};
  a.lights = lights_one;
  b.lights = lights_mixed;
  uint64_t rays = 0;
  shade_packet(context, one, a, rays);
  shade_packet(context, mixed, b, rays);
  const auto same = [](float x, float y) { return std::memcmp(&x, &y, sizeof(float)) == 0; };
  int compared = 0;
  for (int lane = 0; lane < W; ++lane) {
    if (!one.active.lanes[lane]) continue;
    for (int c = 0; c < 3; ++c) {
      EXPECT_TRUE(same(a.color[c][lane], b.color[c][lane])) << what << " colour, lane " << lane << " channel " << c;
      EXPECT_TRUE(same(a.ambient[c][lane], b.ambient[c][lane])) << what << " ambient, lane " << lane;
      EXPECT_TRUE(same(a.emission[c][lane], b.emission[c][lane])) << what << " emission, lane " << lane;
      EXPECT_TRUE(same(a.albedo[c][lane], b.albedo[c][lane])) << what << " albedo, lane " << lane;
      for (int l = 0; l < 2; ++l) {
        EXPECT_TRUE(same(lights_one[l].diffuse[c][lane], lights_mixed[l].diffuse[c][lane]))
            << what << " light " << l << " diffuse, lane " << lane;
        EXPECT_TRUE(same(lights_one[l].specular[c][lane], lights_mixed[l].specular[c][lane]))
            << what << " light " << l << " specular, lane " << lane;
      }
    }
    ++compared;
  }
  EXPECT_EQ(compared, W - 1);
  // The lights do reach the packet (a comparison of zeros would prove nothing).
  EXPECT_GT(lights_one[0].diffuse[0][0] + lights_one[1].specular[1][W - 1], 0.0f) << what;
}

TEST(Shading, PacketOnOneTexturedMaterialShadesAsLaneByLane) {
  for (bool own_ambient : {false, true}) {
    for (std::optional<ReflectionModel> forced :
         {std::optional<ReflectionModel>{}, std::optional(ReflectionModel::phong)}) {
      const Scene scene = textured_scene(own_ambient, forced);
      for (ShadingMode mode : {ShadingMode::phong, ShadingMode::flat, ShadingMode::gouraud}) {
        for (int variant = 0; variant < 4; ++variant) {
          ShadingContext context;
          context.scene = &scene;
          context.viewer.eye = Vec3(0.5f, -1.0f, 4.0f);
          context.options.mode = mode;
          context.options.shadows = false;
          if (variant == 1) context.options.model = ReflectionModel::phong;
          if (variant == 2) context.options.normalization = LobeNormalization::three;
          if (variant == 3) {
            context.options.specular = Color(1.0f);
            context.options.shininess = 17.0f;
            context.options.ambient_light = Color(0.5f);
          }
          const std::string what = "ambient " + std::to_string(own_ambient) + ", forced " +
                                   std::to_string(forced.has_value()) + ", mode " + std::to_string(int(mode)) +
                                   ", variant " + std::to_string(variant) + ":";
          expect_same_lanes<16>(context, what + " 16 lanes");
          expect_same_lanes<8>(context, what + " 8 lanes");
        }
      }
    }
  }
}

}  // namespace
}  // namespace phongrt
