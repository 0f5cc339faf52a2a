// phongrt/material.h — surface appearance as Phong parameters, and textures sampled by uv. Loaders map
// their formats' materials (glTF metallic-roughness, MTL) onto this; shading only sees the result.
#pragma once

#include "phongrt/isa.h"
#include "phongrt/math.h"
#include "phongrt/reflection.h"

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace phongrt {

/// Texture coordinate wrapping outside [0, 1] (glTF sampler wrapS / wrapT).
enum class WrapMode { repeat, clamp_to_edge, mirrored_repeat };

/// How a lookup between texel centres reads the texture (glTF sampler magFilter): blended from the four nearest
/// texels, or the one the point lies in.
enum class TextureFilter { linear, nearest };

/// A decoded image: RGBA, linear light (colour textures are sRGB-decoded when loaded).
struct Texture {
  std::string name;
  int width = 0;
  int height = 0;
  std::vector<Vec4> texels;  ///< row-major, row 0 = top of the image (v = 0 in glTF's convention)
};

/// How a material reads a texture.
struct TextureRef {
  int texture = -1;  ///< index into Scene::textures; -1 = none
  int texcoord = 0;  ///< which uv set of the mesh (TEXCOORD_n)
  WrapMode wrap_s = WrapMode::repeat;
  WrapMode wrap_t = WrapMode::repeat;
  TextureFilter filter = TextureFilter::linear;
  /// uv' = uv_transform · (u, v, 1) (KHR_texture_transform); identity by default.
  Mat3 uv_transform{1.0f};

  bool valid() const { return texture >= 0; }
};

/// glTF's metallic-roughness texture (linear; G = roughness, B = metallic) and the factors it scales. With a
/// texture, kd, ks and the Blinn-Phong exponent follow each texel by the same mapping as the factors alone:
/// kd = base·(1 − m), ks = F0·(1 − m) + base·m, n = blinn_exponent_from_roughness(r) (DESIGN.md §6).
struct MetallicRoughness {
  TextureRef texture;  ///< invalid: the material's kd, ks and shininess already hold the factors' mapping
  float metallic = 1.0f;
  float roughness = 1.0f;
  Color dielectric_f0{0.04f};  ///< F0 of the dielectric part (KHR_materials_specular scales it)
};

/// glTF alpha modes; `d` of MTL maps to blend.
enum class AlphaMode { opaque, mask, blend };

/// Phong parameters of one material. At a surface point, with t = the texture colour (1 without one):
/// kd = diffuse·t, ks = specular + specular_tint·t, ka = ambient (or the albedo), albedo = base_color·t.
struct Material {
  std::string name;
  Color base_color{0.8f};      ///< glTF baseColorFactor / MTL Kd: the surface colour (the albedo AOV)
  TextureRef base_color_texture;
  Color diffuse{0.8f};         ///< kd factor: base_color·(1 − metallic) for glTF
  Color specular{0.04f};       ///< ks part independent of the texture
  Color specular_tint{0.0f};   ///< ks part proportional to the texture colour (metallic·baseColor)
  std::optional<Color> ambient;  ///< ka; unset: ka = the albedo
  float shininess = 32.0f;     ///< lobe exponent, for the lobe named by `shininess_model`
  ReflectionModel shininess_model = ReflectionModel::blinn_phong;
  std::optional<ReflectionModel> model;  ///< forces a lobe for this material (scene-file override)
  Color emission{0.0f};        ///< emitted radiance, added unlit (glTF emissive × strength)
  TextureRef emission_texture;
  float alpha = 1.0f;          ///< baseColorFactor.a / MTL d, times the texture's alpha
  AlphaMode alpha_mode = AlphaMode::opaque;
  float alpha_cutoff = 0.5f;
  bool double_sided = false;
  MetallicRoughness metallic_roughness;  ///< per-texel metallic and roughness (glTF), when textured

  /// Every texture reference of the material, to re-index or check them all.
  std::array<TextureRef*, 3> texture_refs() {
    return {&base_color_texture, &emission_texture, &metallic_roughness.texture};
  }
  std::array<const TextureRef*, 3> texture_refs() const {
    return {&base_color_texture, &emission_texture, &metallic_roughness.texture};
  }
};

/// A material evaluated at a point: every texture read, every default resolved. (Its alpha, for alpha masks, is
/// surface_alpha's: surface.h.)
struct MaterialSample {
  Color kd{0.0f}, ks{0.0f}, ka{0.0f}, albedo{0.0f}, emission{0.0f};
  std::optional<float> blinn_shininess;  ///< the exponent of this texel (metallic-roughness textures)
};

/// A material evaluated at up to kMaxLanes points: MaterialSample's fields as structure of arrays ([channel][lane]).
struct MaterialSampleLanes {
  float kd[3][kMaxLanes], ks[3][kMaxLanes], ka[3][kMaxLanes], albedo[3][kMaxLanes], emission[3][kMaxLanes];
  float blinn_shininess[kMaxLanes];  ///< read only when has_blinn_shininess
  bool has_blinn_shininess = false;  ///< the material has a metallic-roughness texture
};

/// Blinn-Phong exponent for a microfacet roughness: α = roughness², n = 2/α² − 2 (the Blinn-Phong lobe of
/// the same width as a Beckmann distribution of width α; Walter et al. 2007), clamped to [1, 8192]: n is 0
/// at roughness 1 (no highlight at all) and infinite at 0; 8192 keeps a point light's highlight about a
/// degree wide rather than a sub-pixel speck.
inline float blinn_exponent_from_roughness(float roughness) {
  // α² = r⁴: r² of a float is exact in a double, so (r²)² is r⁴ rounded once, without std::pow's cost (a glTF
  // metallic-roughness texture asks for this at every shaded point). Over every float in [0, 1] the exponent is the
  // one std::pow(r, 4.0) gave. Inline, so that a lane loop over it vectorises.
  const double r = std::clamp(roughness, 0.0f, 1.0f), r2 = r * r;
  const double alpha2 = r2 * r2;
  const double exponent = alpha2 > 0.0 ? 2.0 / alpha2 - 2.0 : 8192.0;
  return static_cast<float>(std::clamp(exponent, 1.0, 8192.0));
}

/// Bilinear (or, with TextureFilter::nearest, nearest-texel) lookup with the reference's wrap modes and uv
/// transform. uv (0,0) is the top-left texel corner.
Vec4 sample_texture(const Texture& texture, const TextureRef& ref, Vec2 uv);

/// sample_texture() at lanes [0, lanes) (lanes ≤ kMaxLanes) of the points (u[i], v[i]), bit for bit: channel c of
/// lane i's texel into rgba[c][i], for the channels c whose bit `channels` sets (1 = R … 8 = A; the others are not
/// written). The AVX-512 form samples sixteen lanes at a time.
void sample_texture_lanes(const Texture& texture, const TextureRef& ref, int lanes, const float* u, const float* v,
                          unsigned channels, float (*rgba)[kMaxLanes]);

/// sample_texture_lanes() in the form `isa` (the baseline where the CPU lacks `isa`): every form writes the same
/// bits. For tests and side-by-side measurements.
void sample_texture_lanes(Isa isa, const Texture& texture, const TextureRef& ref, int lanes, const float* u,
                          const float* v, unsigned channels, float (*rgba)[kMaxLanes]);

/// Evaluates `material` at lanes [0, lanes) (lanes ≤ kMaxLanes) of the texture coordinates uv[set][0 = u, 1 = v][lane]
/// (TEXCOORD_0 and _1), every lane at once: the one implementation of the mapping, the textures read by
/// sample_texture_lanes.
void evaluate_material_lanes(const Material& material, const std::vector<Texture>& textures, int lanes,
                             const float (&uv)[2][2][kMaxLanes], MaterialSampleLanes& out);

/// Evaluates `material` at texture coordinates `uv[0..1]` (TEXCOORD_0 and _1): evaluate_material_lanes' one lane.
MaterialSample evaluate_material(const Material& material, const std::vector<Texture>& textures,
                                 const Vec2 uv[2]);

/// True when `material` reads no texture, so evaluate_material gives the same sample at every uv.
inline bool is_uniform(const Material& material) {
  return !material.base_color_texture.valid() && !material.metallic_roughness.texture.valid() &&
         !material.emission_texture.valid();
}

/// The exponent to use for `model` when the material's exponent was given for its own model.
float shininess_for(const Material& material, ReflectionModel model);

}  // namespace phongrt
