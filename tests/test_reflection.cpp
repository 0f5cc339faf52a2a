// Tests of the reflection models against values derived by hand (DESIGN.md §3).
#include "phongrt/reflection.h"

#include <gtest/gtest.h>

namespace phongrt {
namespace {

// Builds L and V around N = +Z with N·L = n_dot_l and N·H = n_dot_h, all in the xz-plane:
// H is chosen first and V is L mirrored about H, so that normalize(L + V) = H.
void make_geometry(float n_dot_l, float n_dot_h, Vec3& n, Vec3& l, Vec3& v) {
  n = Vec3(0, 0, 1);
  l = Vec3(std::sqrt(1 - n_dot_l * n_dot_l), 0, n_dot_l);
  const Vec3 h(std::sqrt(1 - n_dot_h * n_dot_h), 0, n_dot_h);
  v = 2.0f * glm::dot(h, l) * h - l;
}

TEST(Reflection, DesignTestVector) {
  // albedo (0.2, 0.5, 0.9), ambient 0.1, shininess 32, white light and specular, N·L = 0.7, N·H = 0.95:
  // 0.1·albedo + 0.7·albedo + 0.95^32 ≈ (0.354, 0.594, 0.914).
  Vec3 n, l, v;
  make_geometry(0.7f, 0.95f, n, l, v);
  ReflectionParams params;
  params.kd = Color(0.2f, 0.5f, 0.9f);
  params.ks = Color(1.0f);
  params.shininess = 32;
  params.model = ReflectionModel::blinn_phong;
  const Reflection r = reflect_light(n, l, v, params);
  const Color total = ambient_reflection(params.kd, Color(0.1f), LobeNormalization::classic) + r.diffuse + r.specular;
  EXPECT_NEAR(total.r, 0.35f, 0.01f);
  EXPECT_NEAR(total.g, 0.59f, 0.01f);
  EXPECT_NEAR(total.b, 0.91f, 0.01f);
  EXPECT_NEAR(r.specular.r, std::pow(0.95f, 32.0f), 1e-4f);
  EXPECT_NEAR(r.diffuse.g, 0.35f, 1e-5f);
}

TEST(Reflection, PhongAndBlinnAgreeWhenLightViewAndNormalCoincide) {
  for (const Vec3 dir : {Vec3(0, 0, 1), glm::normalize(Vec3(0.3f, -0.5f, 0.8f))}) {
    ReflectionParams params;
    params.kd = Color(0.3f);
    params.ks = Color(0.7f, 0.6f, 0.5f);
    params.shininess = 40;
    params.model = ReflectionModel::phong;
    const Reflection phong = reflect_light(dir, dir, dir, params);
    params.model = ReflectionModel::blinn_phong;
    const Reflection blinn = reflect_light(dir, dir, dir, params);
    // R = 2(N·N)N − N = N and H = N: both lobes are 1, specular = ks (up to float rounding of R·V,
    // raised to the 40th power).
    EXPECT_NEAR(phong.specular.r, 0.7f, 1e-4f);
    EXPECT_NEAR(phong.specular.b, blinn.specular.b, 1e-4f);
    EXPECT_NEAR(phong.diffuse.g, 0.3f, 1e-6f);
  }
}

TEST(Reflection, NoSpecularWhereTheLightIsBehindTheSurface) {
  const Vec3 n(0, 0, 1);
  // The viewer sits exactly in the mirror direction of L, yet N·L ≤ 0 must give no highlight.
  for (const float n_dot_l : {0.0f, -0.2f, -1.0f}) {
    const Vec3 l(std::sqrt(1 - n_dot_l * n_dot_l), 0, n_dot_l);
    const Vec3 v = 2.0f * glm::dot(n, l) * n - l;
    for (const ReflectionModel model : {ReflectionModel::phong, ReflectionModel::blinn_phong}) {
      for (const LobeNormalization norm :
           {LobeNormalization::classic, LobeNormalization::normalized, LobeNormalization::three}) {
        ReflectionParams params;
        params.model = model;
        params.normalization = norm;
        const Reflection r = reflect_light(n, l, v, params);
        EXPECT_EQ(r.specular, Color(0.0f));
        EXPECT_EQ(r.diffuse, Color(0.0f));
      }
    }
  }
}

TEST(Reflection, ExponentLaw) {
  // lobe^(a+b) = lobe^a · lobe^b for the same geometry (ks = 1).
  Vec3 n, l, v;
  make_geometry(0.8f, 0.97f, n, l, v);
  const auto spec = [&](float exponent, ReflectionModel model) {
    ReflectionParams p;
    p.ks = Color(1.0f);
    p.shininess = exponent;
    p.model = model;
    return reflect_light(n, l, v, p).specular.r;
  };
  for (const ReflectionModel model : {ReflectionModel::phong, ReflectionModel::blinn_phong}) {
    EXPECT_NEAR(spec(30, model), spec(10, model) * spec(20, model), 1e-6f);
    EXPECT_NEAR(spec(0.5f, model) * spec(0.5f, model), spec(1, model), 1e-6f);
  }
}

TEST(Reflection, BlinnExponentFourTimesPhongMatchesNearThePeak) {
  // In the plane of N, L, V the angle between R and V is twice the angle θ between N and H, so
  // (R·V)^n = cos(2θ)^n ≈ e^(−2nθ²) ≈ cos(θ)^(4n) = (N·H)^(4n) for small θ.
  const float theta = glm::radians(4.0f);
  Vec3 n, l, v;
  make_geometry(0.9f, std::cos(theta), n, l, v);
  ReflectionParams p;
  p.ks = Color(1.0f);
  p.model = ReflectionModel::phong;
  p.shininess = 20;
  const float phong = reflect_light(n, l, v, p).specular.r;
  EXPECT_NEAR(phong, std::pow(std::cos(2 * theta), 20.0f), 1e-5f);
  p.model = ReflectionModel::blinn_phong;
  p.shininess = blinn_from_phong_exponent(20);
  const float blinn = reflect_light(n, l, v, p).specular.r;
  EXPECT_NEAR(blinn / phong, 1.0f, 0.02f);
}

TEST(Reflection, NormalizedLobesAtThePeak) {
  // N = L = V: lobe = 1 and N·L = 1, so only the normalisation constants remain.
  const Vec3 n(0, 0, 1);
  ReflectionParams p;
  p.kd = Color(0.5f);
  p.ks = Color(0.25f);
  p.shininess = 24;
  p.normalization = LobeNormalization::normalized;
  p.model = ReflectionModel::blinn_phong;
  Reflection r = reflect_light(n, n, n, p);
  EXPECT_NEAR(r.diffuse.r, 0.5f / kPi, 1e-6f);
  EXPECT_NEAR(r.specular.r, 0.25f * 32.0f / (8.0f * kPi), 1e-6f);
  p.model = ReflectionModel::phong;
  r = reflect_light(n, n, n, p);
  EXPECT_NEAR(r.specular.r, 0.25f * 26.0f / (2.0f * kPi), 1e-6f);
}

TEST(Reflection, ThreeJsFresnelLimits) {
  // Normal incidence: F ≈ F0 (2^−12.54 of the rest); grazing: F = 1.
  const Color f0(0.04f, 0.5f, 1.0f);
  const Color at_normal = schlick_fresnel(f0, 1.0f);
  EXPECT_NEAR(at_normal.r, 0.04f, 2e-4f);
  EXPECT_NEAR(at_normal.g, 0.5f, 1e-4f);
  EXPECT_EQ(schlick_fresnel(f0, 0.0f), Color(1.0f));
  // three.js's specular at the peak: F0 · (n+2)/(8π) with N·L = 1; diffuse kd/π; ambient /π.
  ReflectionParams p;
  p.kd = Color(1.0f);
  p.ks = Color(0.04f);
  p.shininess = 30;
  p.normalization = LobeNormalization::three;
  const Vec3 n(0, 0, 1);
  const Reflection r = reflect_light(n, n, n, p);
  EXPECT_NEAR(r.specular.r, schlick_fresnel(Color(0.04f), 1.0f).r * 32.0f / (8.0f * kPi), 1e-6f);
  EXPECT_NEAR(r.diffuse.r, 1.0f / kPi, 1e-6f);
  EXPECT_NEAR(ambient_reflection(Color(1.0f), Color(0.5f), LobeNormalization::three).r, 0.5f / kPi, 1e-7f);
}

TEST(Reflection, LobePowerIsThePowerWithinItsStatedError) {
  // The stated bound: 3e-7·(1 + |n·log2 x|) relative, against double-precision pow.
  for (const double n : {0.0, 0.5, 1.0, 2.0, 7.3, 32.0, 128.0, 1000.0, 8192.0}) {
    for (double x = 1.0; x > 1e-7; x *= 0.937) {
      const double exact = std::pow(x, n);
      if (exact < 1e-37) continue;  // below 2^-126 the power is 0 by design
      const double got = lobe_power(static_cast<float>(x), static_cast<float>(n));
      const double exact_of_float = std::pow(static_cast<double>(static_cast<float>(x)), n);
      const double bound = 3e-7 * (1.0 + std::abs(n * std::log2(x)));
      EXPECT_NEAR(got / exact_of_float, 1.0, bound) << "x = " << x << ", n = " << n;
    }
  }
  EXPECT_EQ(lobe_power(1.0f, 8192.0f), 1.0f);  // exactly: a highlight's peak stays ks
  EXPECT_EQ(lobe_power(0.3f, 0.0f), 1.0f);
  EXPECT_EQ(lobe_power(0.0f, 0.0f), 0.0f);  // a lobe facing away is 0 even for n = 0
  EXPECT_EQ(lobe_power(-0.5f, 2.0f), 0.0f);
  EXPECT_EQ(lobe_power(std::nanf(""), 2.0f), 0.0f);
  EXPECT_EQ(lobe_power(1e-30f, 8192.0f), 0.0f);
  const float subnormal = 1e-40f;
  EXPECT_NEAR(lobe_power(subnormal, 0.5f) / std::sqrt(static_cast<double>(subnormal)), 1.0,
              3e-7 * (1.0 + 0.5 * 133.0));  // the bound, with |log2 x| = 133
}

TEST(Reflection, EveryLaneOfAPacketIsEvaluatedAsAlone) {
  // 16 lanes of different geometry, materials and lobes in one call give each lane's own reflect_light.
  for (const LobeNormalization normalization :
       {LobeNormalization::classic, LobeNormalization::normalized, LobeNormalization::three}) {
    ReflectionLanes in;
    ReflectionParams params[kMaxLanes];
    Vec3 n[kMaxLanes], l[kMaxLanes], v[kMaxLanes];
    for (int i = 0; i < kMaxLanes; ++i) {
      const float a = 0.37f * static_cast<float>(i);
      n[i] = glm::normalize(Vec3(std::sin(a), 1.0f, std::cos(2.0f * a)));
      l[i] = glm::normalize(Vec3(std::cos(a), 0.5f + 0.1f * static_cast<float>(i % 5) - 0.3f, std::sin(3.0f * a)));
      v[i] = glm::normalize(Vec3(0.2f, 1.0f, std::sin(a)));
      params[i].kd = Color(0.1f * static_cast<float>(i % 7), 0.5f, 0.9f);
      params[i].ks = Color(0.04f, 0.3f + 0.02f * static_cast<float>(i), 1.0f);
      params[i].shininess = 1.0f + 10.0f * static_cast<float>(i);
      params[i].model = i % 2 ? ReflectionModel::phong : ReflectionModel::blinn_phong;
      params[i].normalization = normalization;
      for (int c = 0; c < 3; ++c) {
        in.normal[c][i] = n[i][c], in.to_light[c][i] = l[i][c], in.to_viewer[c][i] = v[i][c];
        in.kd[c][i] = params[i].kd[c], in.ks[c][i] = params[i].ks[c];
      }
      in.shininess[i] = params[i].shininess;
      in.phong_lobe[i] = uses_phong_lobe(params[i].model, normalization) ? 1 : 0;
    }
    ReflectionLanesResult out;
    reflect_light_lanes(kMaxLanes, normalization, in, out);
    int lit = 0;
    for (int i = 0; i < kMaxLanes; ++i) {
      const Reflection alone = reflect_light(n[i], l[i], v[i], params[i]);
      lit += alone.diffuse.g > 0.0f ? 1 : 0;
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(out.diffuse[c][i], alone.diffuse[c], 1e-6f * std::abs(alone.diffuse[c])) << "lane " << i;
        EXPECT_NEAR(out.specular[c][i], alone.specular[c], 1e-6f * std::abs(alone.specular[c])) << "lane " << i;
      }
    }
    EXPECT_GT(lit, 4);  // the lanes cover lit and unlit cases
    EXPECT_LT(lit, kMaxLanes);
  }
}

}  // namespace
}  // namespace phongrt
