// shade_packet's material terms: each material of a packet is evaluated once over the lanes on it (a textured one
// every lane at once, an untextured one from the context's table when it has one), and every lane must shade
// exactly as the scalar functions shade that lane alone (evaluate_material, reflection_params, ambient_reflection,
// illuminate), whatever the other lanes are on.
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

// Material 0 is textured (base colour, metallic-roughness and emission textures, each read its own way), material 1
// textured otherwise (its base colour from the second uv set, repeated; no other texture), materials 2 and 3
// untextured. Two lights, no shadows (nothing is traced, so no Accel is needed).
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
  Material plain = m, other_plain = m;
  other_plain.base_color = other_plain.diffuse = Color(0.1f, 0.8f, 0.3f);
  other_plain.shininess = 90.0f;
  other_plain.model = std::nullopt;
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
  Material other = plain;
  other.base_color_texture.texture = 2;
  other.base_color_texture.texcoord = 1;
  other.shininess = 12.0f;
  scene.materials = {m, other, plain, other_plain};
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
// inactive; lane i on material_of(i).
template <int W, class MaterialOf>
ShadingBatch<W> packet_on(MaterialOf material_of) {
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
    s.material[lane] = material_of(lane);
    batch.pixel_x[lane] = static_cast<uint32_t>(lane);
  }
  return batch;
}

// shade_packet of `batch` against each active lane shaded alone by the scalar functions, bit for bit: the lane's
// colour, ambient, emission and albedo, and each light's diffuse, specular and visibility. shade_packet starts each
// light's sums at zero and adds a facing light's unshadowed terms; the reference does the same sums.
template <int W>
void expect_lanes_shade_alone(const ShadingContext& context, const ShadingBatch<W>& batch, const std::string& what) {
  const Scene& scene = *context.scene;
  const ShadingOptions& options = context.options;
  LightLanes<W> lights[2];
  ShadedBatch<W> out{};
  out.lights = lights;
  uint64_t rays = 0;
  shade_packet(context, batch, out, rays);
  const auto same = [](float x, float y) { return std::memcmp(&x, &y, sizeof(float)) == 0; };
  int compared = 0;
  float light_reaching = 0.0f;
  for (int lane = 0; lane < W; ++lane) {
    if (!batch.active.lanes[lane]) continue;
    light_reaching += lights[0].diffuse[0][lane] + lights[1].specular[1][lane];
    const SurfacePoint sp = batch.surface.point(lane);
    const Material& material = scene.materials[sp.material];
    const Vec2 uv[2] = {sp.uv[0], sp.uv[1]};
    const MaterialSample sample = evaluate_material(material, scene.textures, uv);
    ReflectionParams params;
    reflection_params(material, sample, options, params);
    const Color ambient =
        ambient_reflection(sample.ka, options.ambient_light.value_or(scene.ambient), options.normalization);
    Color color = ambient + sample.emission;
    for (size_t l = 0; l < scene.lights.size(); ++l) {
      LightContribution c;
      illuminate(sp, params, scene.lights[l], Vec2(0.5f), context.viewer, options.mode, c);
      const Color diffuse = Color(0.0f) + (c.facing ? c.diffuse : Color(0.0f));
      const Color specular = Color(0.0f) + (c.facing ? c.specular : Color(0.0f));
      color = color + (diffuse + specular);
      EXPECT_TRUE(same(lights[l].visibility[lane], c.facing ? 1.0f : 0.0f)) << what << " light " << l << ", lane " << lane;
      for (int k = 0; k < 3; ++k) {
        EXPECT_TRUE(same(lights[l].diffuse[k][lane], diffuse[k])) << what << " light " << l << " diffuse, lane " << lane;
        EXPECT_TRUE(same(lights[l].specular[k][lane], specular[k]))
            << what << " light " << l << " specular, lane " << lane;
      }
    }
    for (int k = 0; k < 3; ++k) {
      EXPECT_TRUE(same(out.color[k][lane], color[k])) << what << " colour, lane " << lane << " channel " << k;
      EXPECT_TRUE(same(out.ambient[k][lane], ambient[k])) << what << " ambient, lane " << lane;
      EXPECT_TRUE(same(out.emission[k][lane], sample.emission[k])) << what << " emission, lane " << lane;
      EXPECT_TRUE(same(out.albedo[k][lane], sample.albedo[k])) << what << " albedo, lane " << lane;
    }
    ++compared;
  }
  EXPECT_EQ(compared, W - 1);
  EXPECT_GT(light_reaching, 0.0f) << what << ": the lights reach the packet (a comparison of zeros proves nothing)";
}

// Packets on one textured material, on one untextured one, and across materials in runs, interleaved and with a
// single odd lane.
template <int W>
void expect_packets_shade_alone(const ShadingContext& context, const std::string& what) {
  expect_lanes_shade_alone(context, packet_on<W>([](int) { return 0u; }), what + " all on 0");
  expect_lanes_shade_alone(context, packet_on<W>([](int) { return 2u; }), what + " all on 2");
  expect_lanes_shade_alone(context, packet_on<W>([](int lane) { return lane == 0 ? 1u : 0u; }), what + " 1, then 0");
  expect_lanes_shade_alone(context, packet_on<W>([](int lane) { return static_cast<uint32_t>(lane % 2); }),
                           what + " 0 and 1 interleaved");
  expect_lanes_shade_alone(context, packet_on<W>([](int lane) { return static_cast<uint32_t>((lane * 5) % 4); }),
                           what + " all four");
  expect_lanes_shade_alone(context, packet_on<W>([](int lane) { return lane < W / 2 ? 3u : 2u; }),
                           what + " 3, then 2");
}

TEST(Shading, EveryLaneOfAPacketShadesAsItWouldAlone) {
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
          // Untextured materials' terms and the sun's sample evaluated per packet, then taken from the context's
          // tables.
          expect_packets_shade_alone<16>(context, what + " 16 lanes,");
          expect_packets_shade_alone<8>(context, what + " 8 lanes,");
          prepare_uniform_terms(context);
          ASSERT_EQ(context.uniform_terms.size(), scene.materials.size());
          ASSERT_EQ(context.uniform_light_samples.size(), scene.lights.size());
          expect_packets_shade_alone<16>(context, what + " prepared, 16 lanes,");
          expect_packets_shade_alone<8>(context, what + " prepared, 8 lanes,");
        }
      }
    }
  }
}

}  // namespace
}  // namespace phongrt
