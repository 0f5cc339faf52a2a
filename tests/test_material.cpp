// Materials and textures: bilinear and nearest sampling between texel centres, the three wrap modes, uv transforms,
// and glTF metallic-roughness evaluated per texel with the same mapping as the factors (DESIGN.md §6).
#include "phongrt/material.h"

#include <gtest/gtest.h>

namespace phongrt {
namespace {

// A 2×2 texture: red, green / blue, white (row 0 on top).
Texture quad_texture() {
  Texture t;
  t.width = t.height = 2;
  t.texels = {Vec4(1, 0, 0, 1), Vec4(0, 1, 0, 1), Vec4(0, 0, 1, 1), Vec4(1, 1, 1, 0.5f)};
  return t;
}

TEST(Material, BilinearSamplingBetweenTexelCentres) {
  const Texture t = quad_texture();
  TextureRef ref;
  ref.texture = 0;
  ref.wrap_s = ref.wrap_t = WrapMode::clamp_to_edge;
  // Texel centres sit at (i + ½)/size: uv (0.25, 0.25) is exactly the red texel.
  EXPECT_EQ(sample_texture(t, ref, Vec2(0.25f, 0.25f)), Vec4(1, 0, 0, 1));
  EXPECT_EQ(sample_texture(t, ref, Vec2(0.75f, 0.75f)), Vec4(1, 1, 1, 0.5f));
  // The centre of the image weighs all four equally.
  const Vec4 mid = sample_texture(t, ref, Vec2(0.5f, 0.5f));
  EXPECT_NEAR(mid.r, 0.5f, 1e-6f);
  EXPECT_NEAR(mid.g, 0.5f, 1e-6f);
  EXPECT_NEAR(mid.b, 0.5f, 1e-6f);
  EXPECT_NEAR(mid.a, 0.875f, 1e-6f);
  // Halfway between red and green along u, on the top row's centre line.
  const Vec4 top = sample_texture(t, ref, Vec2(0.5f, 0.25f));
  EXPECT_NEAR(top.r, 0.5f, 1e-6f);
  EXPECT_NEAR(top.g, 0.5f, 1e-6f);
}

TEST(Material, NearestSamplingTakesTheTexelThePointLiesIn) {
  const Texture t = quad_texture();
  TextureRef ref;
  ref.texture = 0;
  ref.filter = TextureFilter::nearest;
  // Between texel centres, where bilinear blends: the texel whose square holds the point, unblended.
  EXPECT_EQ(sample_texture(t, ref, Vec2(0.49f, 0.49f)), Vec4(1, 0, 0, 1));
  EXPECT_EQ(sample_texture(t, ref, Vec2(0.51f, 0.49f)), Vec4(0, 1, 0, 1));
  EXPECT_EQ(sample_texture(t, ref, Vec2(0.49f, 0.51f)), Vec4(0, 0, 1, 1));
  EXPECT_EQ(sample_texture(t, ref, Vec2(0.99f, 0.99f)), Vec4(1, 1, 1, 0.5f));
  // Repeat wraps whole texels: u 1.2 is u 0.2's texel, u −0.2 is u 0.8's.
  EXPECT_EQ(sample_texture(t, ref, Vec2(1.2f, 0.2f)), Vec4(1, 0, 0, 1));
  EXPECT_EQ(sample_texture(t, ref, Vec2(-0.2f, 0.2f)), Vec4(0, 1, 0, 1));
  ref.wrap_s = WrapMode::clamp_to_edge;
  EXPECT_EQ(sample_texture(t, ref, Vec2(-0.2f, 0.2f)), Vec4(1, 0, 0, 1));
}

TEST(Material, WrapModes) {
  const Texture t = quad_texture();
  TextureRef ref;
  ref.texture = 0;
  // u = 1.25 is texel column 2 → repeat: column 0 (red); mirrored: column 1 (green); clamp: column 1.
  ref.wrap_s = WrapMode::repeat;
  EXPECT_EQ(sample_texture(t, ref, Vec2(1.25f, 0.25f)), Vec4(1, 0, 0, 1));
  ref.wrap_s = WrapMode::mirrored_repeat;
  EXPECT_EQ(sample_texture(t, ref, Vec2(1.25f, 0.25f)), Vec4(0, 1, 0, 1));
  ref.wrap_s = WrapMode::clamp_to_edge;
  EXPECT_EQ(sample_texture(t, ref, Vec2(7.0f, 0.25f)), Vec4(0, 1, 0, 1));
  // Negative coordinates repeat too: u = −0.25 is column −1 → column 1.
  ref.wrap_s = WrapMode::repeat;
  EXPECT_EQ(sample_texture(t, ref, Vec2(-0.25f, 0.25f)), Vec4(0, 1, 0, 1));
  // A uv transform that swaps u and v reads the blue texel where (0.75, 0.25) would be green.
  ref.uv_transform = Mat3(Vec3(0, 1, 0), Vec3(1, 0, 0), Vec3(0, 0, 1));
  EXPECT_EQ(sample_texture(t, ref, Vec2(0.75f, 0.25f)), Vec4(0, 0, 1, 1));
}

TEST(Material, MetallicRoughnessTextureFollowsTheFactorMapping) {
  // A 1×1 metallic-roughness texel: roughness (G) 0.5, metallic (B) 0.25, scaled by factors 1 and 0.8.
  std::vector<Texture> textures(1);
  textures[0].width = textures[0].height = 1;
  textures[0].texels = {Vec4(0.0f, 0.5f, 0.25f, 1.0f)};
  Material m;
  m.base_color = Color(0.6f, 0.4f, 0.2f);
  m.metallic_roughness.texture.texture = 0;
  m.metallic_roughness.metallic = 0.8f;
  m.metallic_roughness.roughness = 1.0f;
  const Vec2 uv[2] = {Vec2(0.5f), Vec2(0.5f)};
  const MaterialSample s = evaluate_material(m, textures, uv);
  const float metallic = 0.8f * 0.25f;
  // kd = base·(1 − m), ks = 0.04·(1 − m) + base·m, n = 2/α² − 2 with α = 0.5² → 30.
  EXPECT_NEAR(s.kd.r, 0.6f * (1 - metallic), 1e-6f);
  EXPECT_NEAR(s.ks.g, 0.04f * (1 - metallic) + 0.4f * metallic, 1e-6f);
  ASSERT_TRUE(s.blinn_shininess.has_value());
  EXPECT_NEAR(*s.blinn_shininess, 30.0f, 1e-4f);
  EXPECT_FLOAT_EQ(blinn_exponent_from_roughness(1.0f), 1.0f);     // clamped up from 0
  EXPECT_FLOAT_EQ(blinn_exponent_from_roughness(0.0f), 8192.0f);  // clamped down from ∞
  // Without the texture, the material's own kd, ks and exponent stand.
  m.metallic_roughness.texture = TextureRef{};
  m.diffuse = Color(0.1f);
  EXPECT_EQ(evaluate_material(m, textures, uv).kd, Color(0.1f));
  EXPECT_FALSE(evaluate_material(m, textures, uv).blinn_shininess.has_value());
}

}  // namespace
}  // namespace phongrt
