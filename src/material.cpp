// material.cpp — texture sampling (bilinear or nearest, glTF wrap modes) and material evaluation, one point or a
// packet's lanes at a time.
#include "phongrt/material.h"

#include "isa_target.h"
#include "row_loads.h"

namespace phongrt {
namespace {

// Maps an integer texel coordinate into [0, size) according to the wrap mode.
int wrap_texel(int i, int size, WrapMode mode) {
  if (static_cast<unsigned>(i) < static_cast<unsigned>(size)) return i;  // inside: every mode keeps it (no division)
  switch (mode) {
    case WrapMode::clamp_to_edge:
      return std::clamp(i, 0, size - 1);
    case WrapMode::mirrored_repeat: {
      const int period = 2 * size;
      int m = i % period;
      if (m < 0) m += period;
      return m < size ? m : period - 1 - m;
    }
    case WrapMode::repeat:
    default: {
      int m = i % size;
      return m < 0 ? m + size : m;
    }
  }
}

}  // namespace

Vec4 sample_texture(const Texture& texture, const TextureRef& ref, Vec2 uv) {
  if (texture.width <= 0 || texture.height <= 0) return Vec4(1.0f);
  const Vec3 st = ref.uv_transform * Vec3(uv, 1.0f);
  // Texel centres sit at half-integers: shift by ½ so that bilinear weights are the fractional parts (nearest:
  // the texel the point lies in, unshifted).
  const float shift = ref.filter == TextureFilter::nearest ? 0.0f : 0.5f;
  float x = st.x * static_cast<float>(texture.width) - shift;
  float y = st.y * static_cast<float>(texture.height) - shift;
  if (!std::isfinite(x) || !std::isfinite(y)) return texture.texels[0];
  // Keep far-away coordinates representable as int; wrapping makes the exact period irrelevant.
  x = std::clamp(x, -1e6f, 1e6f);
  y = std::clamp(y, -1e6f, 1e6f);
  const auto at = [&](int px, int py) { return texture.texels[static_cast<size_t>(py) * texture.width + px]; };
  if (ref.filter == TextureFilter::nearest) {
    return at(wrap_texel(static_cast<int>(std::floor(x)), texture.width, ref.wrap_s),
              wrap_texel(static_cast<int>(std::floor(y)), texture.height, ref.wrap_t));
  }
  const float fx = std::floor(x), fy = std::floor(y);
  const float tx = x - fx, ty = y - fy;
  const int x0 = static_cast<int>(fx), y0 = static_cast<int>(fy);
  const int xa = wrap_texel(x0, texture.width, ref.wrap_s), xb = wrap_texel(x0 + 1, texture.width, ref.wrap_s);
  const int ya = wrap_texel(y0, texture.height, ref.wrap_t), yb = wrap_texel(y0 + 1, texture.height, ref.wrap_t);
  const Vec4 top = glm::mix(at(xa, ya), at(xb, ya), tx);
  const Vec4 bottom = glm::mix(at(xa, yb), at(xb, yb), tx);
  return glm::mix(top, bottom, ty);
}

namespace {

// sample_texture_lanes lane by lane: the baseline form.
void sample_texture_lanes_one_by_one(const Texture& texture, const TextureRef& ref, int lanes, const float* u,
                                     const float* v, unsigned channels, float (*rgba)[kMaxLanes]) {
  for (int i = 0; i < lanes; ++i) {
    const Vec4 texel = sample_texture(texture, ref, Vec2(u[i], v[i]));
    for (int c = 0; c < 4; ++c) {
      if (channels >> c & 1u) rgba[c][i] = texel[c];
    }
  }
}

#if PHONGRT_AVX512_KERNELS
// GCC 12 flags the undefined source operand that its unmasked AVX-512 intrinsics pass as maybe-uninitialized
// (clang has no such warning).
#if !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
PHONGRT_TARGET_AVX512 inline __m512 floor_lanes(__m512 x) {
  return _mm512_roundscale_ps(x, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
}

// i mod p in [0, p) (the mathematical modulo, which repeat and mirrored_repeat take) for |i| ≤ 2^24 and
// 0 < p < 2^24: the floor of the rounded quotient of the exact floats i and p is the true one or one off, and the
// remainder is moved back into [0, p) by one step either way.
PHONGRT_TARGET_AVX512 inline __m512i floor_mod_lanes(__m512i i, __m512i p) {
  const __m512 quotient = floor_lanes(_mm512_div_ps(_mm512_cvtepi32_ps(i), _mm512_cvtepi32_ps(p)));
  __m512i m = _mm512_sub_epi32(i, _mm512_mullo_epi32(_mm512_cvttps_epi32(quotient), p));
  m = _mm512_mask_add_epi32(m, _mm512_cmplt_epi32_mask(m, _mm512_setzero_si512()), m, p);
  return _mm512_mask_sub_epi32(m, _mm512_cmpge_epi32_mask(m, p), m, p);
}

// wrap_texel of sixteen lanes (|i| ≤ 2^24).
PHONGRT_TARGET_AVX512 inline __m512i wrap_texel_lanes(__m512i i, int size, WrapMode mode) {
  const __m512i n = _mm512_set1_epi32(size);
  const __mmask16 inside = _mm512_cmplt_epu32_mask(i, n);
  if (inside == 0xFFFF) return i;
  __m512i wrapped;
  switch (mode) {
    case WrapMode::clamp_to_edge:
      wrapped = _mm512_min_epi32(_mm512_max_epi32(i, _mm512_setzero_si512()),
                                 _mm512_sub_epi32(n, _mm512_set1_epi32(1)));
      break;
    case WrapMode::mirrored_repeat: {
      const __m512i period = _mm512_add_epi32(n, n);
      const __m512i m = floor_mod_lanes(i, period);
      const __m512i mirrored = _mm512_sub_epi32(_mm512_sub_epi32(period, _mm512_set1_epi32(1)), m);
      wrapped = _mm512_mask_mov_epi32(mirrored, _mm512_cmplt_epi32_mask(m, n), m);
      break;
    }
    case WrapMode::repeat:
    default:
      wrapped = floor_mod_lanes(i, n);
  }
  return _mm512_mask_mov_epi32(wrapped, inside, i);
}

// std::clamp(x, lo, hi) of sixteen lanes.
PHONGRT_TARGET_AVX512 inline __m512 clamp_lanes(__m512 x, __m512 lo, __m512 hi) {
  x = _mm512_mask_mov_ps(x, _mm512_cmp_ps_mask(x, lo, _CMP_LT_OQ), lo);
  return _mm512_mask_mov_ps(x, _mm512_cmp_ps_mask(hi, x, _CMP_LT_OQ), hi);
}

// The index in floats of texel (x, y)'s red channel, rows `row` texels long.
PHONGRT_TARGET_AVX512 inline __m512i texel_index_lanes(__m512i x, __m512i y, __m512i row) {
  return _mm512_slli_epi32(_mm512_add_epi32(_mm512_mullo_epi32(y, row), x), 2);
}

// The texels at the float indices `at` (of their red channels), all four channels, by row loads.
PHONGRT_TARGET_AVX512 inline void load_texels(const float* texels, __m512i at, __m512 (&rgba)[4]) {
  alignas(64) int32_t index[kMaxLanes];
  _mm512_store_si512(index, at);
  row_loads::load_rows<4>([&](int i) { return texels + index[i]; }, rgba);
}

// sample_texture of sixteen lanes at a time: the same IEEE operations in the same order (no FMA contraction), each
// texel's four channels loaded at once (load_texels). Needs texel indices × 4 below 2^31.
PHONGRT_TARGET_AVX512 void sample_texture_lanes_avx512(const Texture& texture, const TextureRef& ref, int lanes,
                                                       const float* u, const float* v, unsigned channels,
                                                       float (*rgba)[kMaxLanes]) {
  const Mat3& m = ref.uv_transform;
  const bool nearest = ref.filter == TextureFilter::nearest;
  const float* texels = &texture.texels[0][0];
  const __m512 one = _mm512_set1_ps(1.0f), shift = _mm512_set1_ps(nearest ? 0.0f : 0.5f);
  const __m512 width = _mm512_set1_ps(static_cast<float>(texture.width));
  const __m512 height = _mm512_set1_ps(static_cast<float>(texture.height));
  const __m512i row = _mm512_set1_epi32(texture.width);
  constexpr int kNotFinite = 0x01 | 0x08 | 0x10 | 0x80;  // fpclass: quiet NaN, +∞, −∞, signalling NaN
  for (int first = 0; first < lanes; first += 16) {
    const __mmask16 k = lanes - first >= 16 ? 0xFFFF : static_cast<__mmask16>((1u << (lanes - first)) - 1u);
    const __m512 uu = _mm512_maskz_loadu_ps(k, u + first), vv = _mm512_maskz_loadu_ps(k, v + first);
    // st = M·(u, v, 1), each row summed left to right as glm's mat3 × vec3 sums it.
    const __m512 s = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(_mm512_set1_ps(m[0][0]), uu),
                                                 _mm512_mul_ps(_mm512_set1_ps(m[1][0]), vv)),
                                   _mm512_mul_ps(_mm512_set1_ps(m[2][0]), one));
    const __m512 t = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(_mm512_set1_ps(m[0][1]), uu),
                                                 _mm512_mul_ps(_mm512_set1_ps(m[1][1]), vv)),
                                   _mm512_mul_ps(_mm512_set1_ps(m[2][1]), one));
    __m512 x = _mm512_sub_ps(_mm512_mul_ps(s, width), shift);
    __m512 y = _mm512_sub_ps(_mm512_mul_ps(t, height), shift);
    // A lane whose x or y is not finite takes texel 0 (computed from 0 meanwhile); the others are clamped.
    const __mmask16 not_finite = _mm512_fpclass_ps_mask(x, kNotFinite) | _mm512_fpclass_ps_mask(y, kNotFinite);
    const __m512 lo = _mm512_set1_ps(-1e6f), hi = _mm512_set1_ps(1e6f);
    x = clamp_lanes(_mm512_mask_mov_ps(x, not_finite, _mm512_setzero_ps()), lo, hi);
    y = clamp_lanes(_mm512_mask_mov_ps(y, not_finite, _mm512_setzero_ps()), lo, hi);
    const __m512 fx = floor_lanes(x);
    const __m512 fy = floor_lanes(y);
    const __m512i x0 = _mm512_cvttps_epi32(fx), y0 = _mm512_cvttps_epi32(fy);
    const __m512i xa = wrap_texel_lanes(x0, texture.width, ref.wrap_s);
    const __m512i ya = wrap_texel_lanes(y0, texture.height, ref.wrap_t);
    if (nearest) {
      __m512 texel[4];
      load_texels(texels, texel_index_lanes(xa, ya, row), texel);
      for (int c = 0; c < 4; ++c) {
        if (!(channels >> c & 1u)) continue;
        _mm512_mask_storeu_ps(rgba[c] + first, k, _mm512_mask_mov_ps(texel[c], not_finite, _mm512_set1_ps(texels[c])));
      }
      continue;
    }
    const __m512 tx = _mm512_sub_ps(x, fx), ty = _mm512_sub_ps(y, fy);
    const __m512 sx = _mm512_sub_ps(one, tx), sy = _mm512_sub_ps(one, ty);
    const __m512i xb = wrap_texel_lanes(_mm512_add_epi32(x0, _mm512_set1_epi32(1)), texture.width, ref.wrap_s);
    const __m512i yb = wrap_texel_lanes(_mm512_add_epi32(y0, _mm512_set1_epi32(1)), texture.height, ref.wrap_t);
    __m512 aa[4], ba[4], ab[4], bb[4];  // the corners' texels
    load_texels(texels, texel_index_lanes(xa, ya, row), aa);
    load_texels(texels, texel_index_lanes(xb, ya, row), ba);
    load_texels(texels, texel_index_lanes(xa, yb, row), ab);
    load_texels(texels, texel_index_lanes(xb, yb, row), bb);
    for (int c = 0; c < 4; ++c) {
      if (!(channels >> c & 1u)) continue;
      // glm::mix(a, b, t) = a·(1 − t) + b·t: along x on both rows, then between the rows.
      const __m512 top = _mm512_add_ps(_mm512_mul_ps(aa[c], sx), _mm512_mul_ps(ba[c], tx));
      const __m512 bottom = _mm512_add_ps(_mm512_mul_ps(ab[c], sx), _mm512_mul_ps(bb[c], tx));
      const __m512 texel = _mm512_add_ps(_mm512_mul_ps(top, sy), _mm512_mul_ps(bottom, ty));
      _mm512_mask_storeu_ps(rgba[c] + first, k, _mm512_mask_mov_ps(texel, not_finite, _mm512_set1_ps(texels[c])));
    }
  }
}
#if !defined(__clang__)
#pragma GCC diagnostic pop
#endif
#endif

}  // namespace

void sample_texture_lanes(Isa isa, const Texture& texture, const TextureRef& ref, int lanes, const float* u,
                          const float* v, unsigned channels, float (*rgba)[kMaxLanes]) {
  if (lanes <= 0) return;
  if (texture.width <= 0 || texture.height <= 0) {  // what sample_texture gives
    for (int c = 0; c < 4; ++c) {
      if (channels >> c & 1u) std::fill(rgba[c], rgba[c] + lanes, 1.0f);
    }
    return;
  }
#if PHONGRT_AVX512_KERNELS
  // The lanes index floats with 32-bit integers: textures of up to 2^29 texels (23170² and more).
  if (isa == Isa::avx512 && isa_supported(Isa::avx512) && texture.texels.size() <= (size_t{1} << 29)) {
    return sample_texture_lanes_avx512(texture, ref, lanes, u, v, channels, rgba);
  }
#endif
  (void)isa;
  sample_texture_lanes_one_by_one(texture, ref, lanes, u, v, channels, rgba);
}

void sample_texture_lanes(const Texture& texture, const TextureRef& ref, int lanes, const float* u, const float* v,
                          unsigned channels, float (*rgba)[kMaxLanes]) {
  sample_texture_lanes(best_isa(), texture, ref, lanes, u, v, channels, rgba);
}

void evaluate_material_lanes(const Material& material, const std::vector<Texture>& textures, int lanes,
                             const float (&uv)[2][2][kMaxLanes], MaterialSampleLanes& out) {
  lanes = std::clamp(lanes, 0, kMaxLanes);
  const auto sample = [&](const TextureRef& ref, unsigned channels, float (*texel)[kMaxLanes]) {
    const int set = ref.texcoord & 1;
    sample_texture_lanes(textures[ref.texture], ref, lanes, uv[set][0], uv[set][1], channels, texel);
  };
  constexpr unsigned kRgb = 0b0111, kGreenBlue = 0b0110;
  // t = the base colour texture's rgb (1 without one): kd = diffuse·t, ks = specular + specular_tint·t,
  // albedo = base_color·t, ka = ambient (or the albedo).
  float tint[4][kMaxLanes];
  if (material.base_color_texture.valid()) {
    sample(material.base_color_texture, kRgb, tint);
  } else {
    for (int c = 0; c < 3; ++c) std::fill(tint[c], tint[c] + lanes, 1.0f);
  }
  for (int c = 0; c < 3; ++c) {
    const float diffuse = material.diffuse[c], specular = material.specular[c], tinted = material.specular_tint[c];
    const float base = material.base_color[c];
    const bool own_ambient = material.ambient.has_value();
    const float ambient = own_ambient ? (*material.ambient)[c] : 0.0f;
    PHONGRT_LANE_LOOP
    for (int lane = 0; lane < lanes; ++lane) {
      out.kd[c][lane] = diffuse * tint[c][lane];
      out.ks[c][lane] = specular + tinted * tint[c][lane];
      out.albedo[c][lane] = base * tint[c][lane];
      out.ka[c][lane] = own_ambient ? ambient : out.albedo[c][lane];
    }
  }
  // A metallic-roughness texture (G = roughness, B = metallic) maps each texel as the factors alone are mapped.
  out.has_blinn_shininess = material.metallic_roughness.texture.valid();
  if (const MetallicRoughness& mr = material.metallic_roughness; out.has_blinn_shininess) {
    float texel[4][kMaxLanes];
    sample(mr.texture, kGreenBlue, texel);
    PHONGRT_LANE_LOOP
    for (int lane = 0; lane < lanes; ++lane) {
      const float metallic = std::clamp(mr.metallic * texel[2][lane], 0.0f, 1.0f);
      const float roughness = std::clamp(mr.roughness * texel[1][lane], 0.0f, 1.0f);
      for (int c = 0; c < 3; ++c) {
        out.kd[c][lane] = out.albedo[c][lane] * (1.0f - metallic);
        out.ks[c][lane] = mr.dielectric_f0[c] * (1.0f - metallic) + out.albedo[c][lane] * metallic;
      }
      out.blinn_shininess[lane] = blinn_exponent_from_roughness(roughness);
    }
  }
  float emission_texel[4][kMaxLanes];
  const bool emission_textured = material.emission_texture.valid();
  if (emission_textured) sample(material.emission_texture, kRgb, emission_texel);
  for (int c = 0; c < 3; ++c) {
    const float emitted = material.emission[c];
    PHONGRT_LANE_LOOP
    for (int lane = 0; lane < lanes; ++lane) {
      out.emission[c][lane] = emission_textured ? emitted * emission_texel[c][lane] : emitted;
    }
  }
}

MaterialSample evaluate_material(const Material& material, const std::vector<Texture>& textures,
                                 const Vec2 uv[2]) {
  float lane_uv[2][2][kMaxLanes];
  for (int set = 0; set < 2; ++set) {
    lane_uv[set][0][0] = uv[set].x;
    lane_uv[set][1][0] = uv[set].y;
  }
  MaterialSampleLanes lanes;
  evaluate_material_lanes(material, textures, 1, lane_uv, lanes);
  MaterialSample sample;
  const auto at = [](const float (&v)[3][kMaxLanes]) { return Color(v[0][0], v[1][0], v[2][0]); };
  sample.kd = at(lanes.kd);
  sample.ks = at(lanes.ks);
  sample.ka = at(lanes.ka);
  sample.albedo = at(lanes.albedo);
  sample.emission = at(lanes.emission);
  if (lanes.has_blinn_shininess) sample.blinn_shininess = lanes.blinn_shininess[0];
  return sample;
}

float shininess_for(const Material& material, ReflectionModel model) {
  if (model == material.shininess_model) return material.shininess;
  return model == ReflectionModel::phong ? phong_from_blinn_exponent(material.shininess)
                                         : blinn_from_phong_exponent(material.shininess);
}

}  // namespace phongrt
