// Materials and textures: bilinear and nearest sampling between texel centres, the three wrap modes, uv transforms,
// and glTF metallic-roughness evaluated per texel with the same mapping as the factors (DESIGN.md §6).
#include "phongrt/material.h"

#include <gtest/gtest.h>

#include <cstring>
#include <limits>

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

// sample_texture_lanes in every form the CPU runs writes sample_texture's bits: every wrap mode on each axis, both
// filters, uv transforms, odd sizes, and points inside, outside, far outside and not finite, in packets of 1 to 16
// lanes; channels not asked for are left as they were.
TEST(Material, TextureLanesAreSampleTextureBitForBit) {
  std::vector<Texture> textures(4);
  const int sizes[4][2] = {{1, 1}, {2, 2}, {3, 5}, {17, 9}};
  uint32_t state = 12345u;
  const auto next = [&] {  // a small LCG: values in [0, 1)
    state = state * 1664525u + 1013904223u;
    return static_cast<float>(state >> 8) / 16777216.0f;
  };
  for (int t = 0; t < 4; ++t) {
    textures[t].width = sizes[t][0];
    textures[t].height = sizes[t][1];
    for (int i = 0; i < sizes[t][0] * sizes[t][1]; ++i) textures[t].texels.emplace_back(next(), next(), next(), next());
  }
  std::vector<float> u, v;
  const float special[] = {0.0f, -0.0f, 1.0f, 0.5f, -1.0f, 1e7f, -1e7f, 3e38f,
                           std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
                           std::numeric_limits<float>::quiet_NaN(), 1.0f / 17.0f, 2.5f / 3.0f, 1e-30f};
  for (float a : special) {
    for (float b : {0.25f, a}) {
      u.push_back(a);
      v.push_back(b);
      u.push_back(b);
      v.push_back(a);
    }
  }
  for (int i = 0; i < 400; ++i) {
    const float spread = i < 200 ? 1.0f : 40.0f;  // inside the texture, then many periods away
    u.push_back((next() * 2.0f - 0.5f) * spread);
    v.push_back((next() * 2.0f - 0.5f) * spread);
  }
  const Mat3 transforms[3] = {Mat3(1.0f), Mat3(Vec3(2.5f, 0.0f, 0.0f), Vec3(0.0f, -1.5f, 0.0f), Vec3(0.3f, 7.0f, 1.0f)),
                              Mat3(Vec3(0.6f, 0.8f, 0.0f), Vec3(-0.8f, 0.6f, 0.0f), Vec3(-0.2f, 0.1f, 1.0f))};
  const WrapMode modes[3] = {WrapMode::repeat, WrapMode::clamp_to_edge, WrapMode::mirrored_repeat};
  const Isa forms[2] = {Isa::baseline, Isa::avx512};
  int compared = 0;
  for (Isa isa : forms) {
    if (!isa_supported(isa)) continue;
    for (const Texture& texture : textures) {
      for (WrapMode s : modes) {
        for (WrapMode t : modes) {
          for (TextureFilter filter : {TextureFilter::linear, TextureFilter::nearest}) {
            for (const Mat3& transform : transforms) {
              TextureRef ref;
              ref.texture = 0;
              ref.wrap_s = s;
              ref.wrap_t = t;
              ref.filter = filter;
              ref.uv_transform = transform;
              for (size_t first = 0, lanes = 1; first < u.size(); first += lanes, lanes = lanes % 16 + 1) {
                const int n = static_cast<int>(std::min(lanes, u.size() - first));
                const unsigned channels = (first / 16) % 2 ? 0b0110u : 0b1111u;
                float rgba[4][kMaxLanes];
                for (auto& channel : rgba) std::fill(channel, channel + kMaxLanes, -7.0f);
                sample_texture_lanes(isa, texture, ref, n, &u[first], &v[first], channels, rgba);
                for (int i = 0; i < kMaxLanes; ++i) {
                  const Vec4 expected =
                      i < n ? sample_texture(texture, ref, Vec2(u[first + i], v[first + i])) : Vec4(-7.0f);
                  for (int c = 0; c < 4; ++c) {
                    const float want = (channels >> c & 1u) ? expected[c] : -7.0f;
                    uint32_t got_bits, want_bits;
                    std::memcpy(&got_bits, &rgba[c][i], 4);
                    std::memcpy(&want_bits, &want, 4);
                    ASSERT_EQ(got_bits, want_bits)
                        << isa_name(isa) << " texture " << texture.width << "x" << texture.height << " uv ("
                        << u[first + i] << ", " << v[first + i] << ") channel " << c << " wrap " << int(s) << "/"
                        << int(t) << " filter " << int(filter);
                  }
                }
                compared += n;
              }
            }
          }
        }
      }
    }
  }
  EXPECT_GT(compared, 0);
}

}  // namespace
}  // namespace phongrt
