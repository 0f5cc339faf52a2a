// material.cpp — texture sampling (bilinear or nearest, glTF wrap modes) and per-point material evaluation.
#include "phongrt/material.h"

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

MaterialSample evaluate_material(const Material& material, const std::vector<Texture>& textures,
                                 const Vec2 uv[2]) {
  Vec4 texel(1.0f);
  if (const TextureRef& ref = material.base_color_texture; ref.valid()) {
    texel = sample_texture(textures[ref.texture], ref, uv[ref.texcoord & 1]);
  }
  const Color tint(texel);
  MaterialSample sample;
  sample.kd = material.diffuse * tint;
  sample.ks = material.specular + material.specular_tint * tint;
  sample.albedo = material.base_color * tint;
  sample.ka = material.ambient.value_or(sample.albedo);
  sample.alpha = material.alpha * texel.a;
  if (const MetallicRoughness& mr = material.metallic_roughness; mr.texture.valid()) {
    const Vec4 t = sample_texture(textures[mr.texture.texture], mr.texture, uv[mr.texture.texcoord & 1]);
    const float metallic = std::clamp(mr.metallic * t.b, 0.0f, 1.0f);
    const float roughness = std::clamp(mr.roughness * t.g, 0.0f, 1.0f);
    sample.kd = sample.albedo * (1.0f - metallic);
    sample.ks = mr.dielectric_f0 * (1.0f - metallic) + sample.albedo * metallic;
    sample.blinn_shininess = blinn_exponent_from_roughness(roughness);
  }
  sample.emission = material.emission;
  if (const TextureRef& ref = material.emission_texture; ref.valid()) {
    sample.emission *= Color(sample_texture(textures[ref.texture], ref, uv[ref.texcoord & 1]));
  }
  return sample;
}

float blinn_exponent_from_roughness(float roughness) {
  // α² = r⁴: r² of a float is exact in a double, so (r²)² is r⁴ rounded once, without std::pow's cost (a glTF
  // metallic-roughness texture asks for this at every shaded point). Over every float in [0, 1] the exponent is the
  // one std::pow(r, 4.0) gave.
  const double r = std::clamp(roughness, 0.0f, 1.0f), r2 = r * r;
  const double alpha2 = r2 * r2;
  const double exponent = alpha2 > 0.0 ? 2.0 / alpha2 - 2.0 : 8192.0;
  return static_cast<float>(std::clamp(exponent, 1.0, 8192.0));
}

float shininess_for(const Material& material, ReflectionModel model) {
  if (model == material.shininess_model) return material.shininess;
  return model == ReflectionModel::phong ? phong_from_blinn_exponent(material.shininess)
                                         : blinn_from_phong_exponent(material.shininess);
}

}  // namespace phongrt
