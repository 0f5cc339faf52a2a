// Light sampling: glTF range window and cone falloff at their defining angles, sphere-light cones,
// directional lights, one-sided area emitters.
#include "phongrt/light.h"
#include "phongrt/shading.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace phongrt {
namespace {

TEST(Light, GltfRangeWindow) {
  // clamp(1 − (d/r)⁴, 0, 1)/d²: at d = r/2 the window is 1 − 1/16.
  EXPECT_NEAR(distance_attenuation(Attenuation::gltf, 2.0f, 4.0f), (1.0f - 1.0f / 16.0f) / 4.0f, 1e-7f);
  EXPECT_EQ(distance_attenuation(Attenuation::gltf, 4.0f, 4.0f), 0.0f);
  EXPECT_EQ(distance_attenuation(Attenuation::gltf, 5.0f, 4.0f), 0.0f);
  EXPECT_NEAR(distance_attenuation(Attenuation::gltf, 3.0f, 0.0f), 1.0f / 9.0f, 1e-7f);  // no range: 1/d²
  EXPECT_NEAR(distance_attenuation(Attenuation::inverse_square, 3.0f, 4.0f), 1.0f / 9.0f, 1e-7f);
  EXPECT_EQ(distance_attenuation(Attenuation::none, 3.0f, 1.0f), 1.0f);
}

TEST(Light, SpotConeFalloffAtTheInnerAndOuterAngles) {
  SpotLight spot;
  spot.inner_cone_radians = 0.3f;
  spot.outer_cone_radians = 0.6f;
  EXPECT_NEAR(spot_cone_factor(spot, std::cos(0.3f)), 1.0f, 1e-5f);
  EXPECT_NEAR(spot_cone_factor(spot, std::cos(0.0f)), 1.0f, 1e-6f);
  EXPECT_NEAR(spot_cone_factor(spot, std::cos(0.6f)), 0.0f, 1e-5f);
  EXPECT_EQ(spot_cone_factor(spot, std::cos(0.8f)), 0.0f);
  // Halfway in cos θ between the two: t = 1/2, glTF's factor t² = 1/4, three.js's smoothstep 1/2.
  const float mid = 0.5f * (std::cos(0.3f) + std::cos(0.6f));
  EXPECT_NEAR(spot_cone_factor(spot, mid), 0.25f, 1e-5f);
  spot.falloff = SpotFalloff::smoothstep;
  EXPECT_NEAR(spot_cone_factor(spot, mid), 0.5f, 1e-5f);
}

TEST(Light, SpotLightSampleAppliesConeAndDistance) {
  Light light;
  light.shape = SpotLight{Vec3(0, 4, 0), Vec3(0, -1, 0), 0.2f, 0.5f, SpotFalloff::gltf};
  light.intensity = 8.0f;
  light.attenuation = Attenuation::inverse_square;
  const LightSample below = sample_light(light, Vec3(0, 0, 0), Vec2(0.5f));
  EXPECT_NEAR(below.radiance.r, 8.0f / 16.0f, 1e-6f);
  EXPECT_NEAR(below.distance, 4.0f, 1e-6f);
  EXPECT_NEAR(glm::length(below.to_light - Vec3(0, 1, 0)), 0.0f, 1e-6f);
  const LightSample outside = sample_light(light, Vec3(4, 0, 0), Vec2(0.5f));  // 45° off the axis
  EXPECT_EQ(outside.radiance, Color(0.0f));
}

TEST(Light, DirectionalLightPointsAgainstItsTravel) {
  Light light;
  light.shape = DirectionalLight{Vec3(0, -2, 0), 0.0f};
  light.intensity = 3.0f;
  const LightSample s = sample_light(light, Vec3(5, 1, 2), Vec2(0.1f, 0.9f));
  EXPECT_EQ(s.to_light, Vec3(0, 1, 0));
  EXPECT_EQ(s.distance, kInfinity);
  EXPECT_EQ(s.radiance, Color(3.0f));
}

TEST(Light, SphereLightSamplesStayInsideTheSubtendedCone) {
  Light light;
  light.shape = PointLight{Vec3(0, 10, 0), 2.0f};
  const float cos_max = std::sqrt(1.0f - 4.0f / 100.0f);
  for (int i = 0; i < 64; ++i) {
    const Vec2 u((i % 8 + 0.5f) / 8.0f, (i / 8 + 0.5f) / 8.0f);
    const LightSample s = sample_light(light, Vec3(0), u);
    EXPECT_GE(s.to_light.y, cos_max - 1e-5f);
    // The sampled point lies on the sphere's surface.
    EXPECT_NEAR(glm::length(s.to_light * s.distance - Vec3(0, 10, 0)), 2.0f, 1e-3f);
  }
  EXPECT_TRUE(is_area_light(light));
}

TEST(Light, QuadAndDiskEmitFromTheirFrontSideOnly) {
  Light quad;
  quad.shape = QuadLight{Vec3(-1, 3, -1), Vec3(2, 0, 0), Vec3(0, 0, 2)};  // edge1 × edge2 = −Y: faces down
  EXPECT_GT(sample_light(quad, Vec3(0, 0, 0), Vec2(0.5f)).radiance.r, 0.99f);
  EXPECT_EQ(sample_light(quad, Vec3(0, 6, 0), Vec2(0.5f)).radiance.r, 0.0f);
  Light disk;
  disk.shape = DiskLight{Vec3(0, 3, 0), Vec3(0, -1, 0), 1.0f};
  const LightSample s = sample_light(disk, Vec3(0), Vec2(0.9f, 0.5f));
  const Vec3 on_light = s.to_light * s.distance;
  EXPECT_NEAR(on_light.y, 3.0f, 1e-5f);
  EXPECT_LE(std::hypot(on_light.x, on_light.z), 1.0f + 1e-5f);
  EXPECT_EQ(sample_light(disk, Vec3(0, 5, 0), Vec2(0.5f)).radiance.r, 0.0f);
}

TEST(Light, ShadowSamplePointsAreTheSingleRaysPoints) {
  // shadow_sample_points gives rays j0 .. j0 + n - 1 of one pixel sample together; each must be the point
  // shadow_sample_point gives that ray alone: for area lights and the sun's disc the Sobol points, for a light
  // without extent the centre.
  Light quad;
  quad.shape = QuadLight{Vec3(-1, 3, -1), Vec3(2, 0, 0), Vec3(0, 0, 2)};
  Light sun;
  sun.shape = DirectionalLight{Vec3(0.3f, -1.0f, 0.2f), 0.0093f};
  Light point;
  point.shape = PointLight{Vec3(0, 4, 0)};
  for (const Light* light : {&quad, &sun, &point}) {
    for (const int count : {1, 5, 16, 40}) {
      for (int j0 = 0; j0 < count; j0 += kMaxLanes) {
        const int n = std::min(kMaxLanes, count - j0);
        Vec2 u[kMaxLanes];
        shadow_sample_points(*light, count, 17, 3, 2, j0, n, 1, 99, u);
        for (int k = 0; k < n; ++k) {
          EXPECT_EQ(u[k], shadow_sample_point(*light, count, 17, 3, 2, j0 + k, 1, 99)) << count << " rays, ray " << j0 + k;
        }
      }
    }
  }
  Vec2 u[2];
  shadow_sample_points(quad, 8, 1, 2, 0, 0, 2, 0, 5, u);
  EXPECT_NE(u[0], u[1]);  // distinct rays, distinct points
  EXPECT_NE(u[0], Vec2(0.5f));
}

}  // namespace
}  // namespace phongrt
