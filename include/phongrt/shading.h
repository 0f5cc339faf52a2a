// phongrt/shading.h — what colour a hit has. The shading mode decides WHERE the one reflection function
// is evaluated (per sample, per vertex, per face: DESIGN.md §4); one light loop handles every light type
// through sample_light(), asks the Accel about visibility with one packet query per light and shadow
// sample, and splits the result into the per-light terms the AOVs need.
#pragma once

#include "phongrt/accel.h"
#include "phongrt/camera.h"
#include "phongrt/reflection.h"
#include "phongrt/scene.h"
#include "phongrt/surface.h"

#include <cstdint>
#include <optional>
#include <vector>

namespace phongrt {

enum class ShadingMode {
  flat,     ///< once per triangle: at its centroid, with the face normal
  gouraud,  ///< at the triangle's three vertices, colours interpolated, visibility at the hit
  phong,    ///< at the hit, with the interpolated and renormalised normal
};

struct ShadingOptions {
  ShadingMode mode = ShadingMode::phong;
  ReflectionModel model = ReflectionModel::blinn_phong;  ///< unless a material forces its own
  LobeNormalization normalization = LobeNormalization::classic;
  std::optional<float> shininess;      ///< overrides every material's exponent
  std::optional<Color> specular;       ///< overrides every material's ks (e.g. white, as textbook shaders)
  std::optional<Color> ambient_light;  ///< overrides the scene's ambient light ia
  bool shadows = true;                 ///< trace shadow rays (off: every facing light is visible)
  /// Ambient occlusion (as OSPRay's SciVis renderer): > 0 replaces the flat ambient by ka·ia times the
  /// share of `ao_samples` cosine-distributed rays that travel `ao_distance` without hitting anything.
  int ao_samples = 0;
  float ao_distance = 1.0f;
};

/// One light's unshadowed contribution at a hit, evaluated where the shading mode says, and the light as
/// seen from the hit itself (where the shadow ray goes).
struct LightContribution {
  Color diffuse{0.0f};
  Color specular{0.0f};
  LightSample at_hit;
  bool facing = false;  ///< the light is on the side the hit's shading normal faces
};

/// The reflection parameters of a material sample under the shading options, into `params`.
void reflection_params(const Material& material, const MaterialSample& sample, const ShadingOptions& options,
                       ReflectionParams& params);

/// Evaluates `light` (sampled with `u`) for the hit `sp` according to `mode`, into `c`.
void illuminate(const SurfacePoint& sp, const ReflectionParams& params, const Light& light, Vec2 u,
                const Viewer& viewer, ShadingMode mode, LightContribution& c);

/// illuminate() for the lanes [0, lanes) of `sp` at once, lane-parallel as shade_packet evaluates them (the same
/// values as one illuminate() each); every lane's params must have the same normalization.
void illuminate_packet(int lanes, const SurfaceLanes& sp, const ReflectionParams* params, const Light& light,
                       const Vec2* u, const Viewer& viewer, ShadingMode mode, LightContribution* c);

/// illuminate_packet for the lanes of kMaxLanes whose `active` is −1 (the others, 0, are neither read for their
/// result nor written in `c`); all kMaxLanes of `params` must have the same normalization.
void illuminate_packet(const int32_t* active, const SurfaceLanes& sp, const ReflectionParams* params,
                       const Light& light, const Vec2* u, const Viewer& viewer, ShadingMode mode, LightContribution* c);

/// illuminate_packet taken apart for lights that look the same from every point (a directional light without a
/// disc), so that many of them (a sun study's time steps) light the same lanes without forming the lanes again:
/// one evaluation point of kMaxLanes lanes, its normals, directions to the viewer and blend weights. The
/// material terms, which many lanes share, are the caller's (set_material_lane).
struct PreparedPoint {
  float normal[3][kMaxLanes], to_viewer[3][kMaxLanes];
  float weight[kMaxLanes];
};

/// Evaluation points per lane in `mode`: Gouraud's three vertices, else one.
int evaluation_points(ShadingMode mode);

/// The lanes' evaluation_points(mode) points into `points`, as illuminate_packet forms them for the lanes whose
/// `active` is −1 (the others reflect nothing).
void prepare_lanes(const int32_t* active, const SurfaceLanes& sp, const ReflectionParams* params, const Viewer& viewer,
                   ShadingMode mode, PreparedPoint* points);

/// Lane `lane`'s material terms (kd, ks, shininess, lobe) in `in`, as illuminate_packet sets them from `params`.
void set_material_lane(ReflectionLanes& in, int lane, const ReflectionParams& params);

/// A light that looks the same from every point, seen as `sample` in every lane, at `points` prepared points
/// (prepare_lanes) whose lanes' material terms are in `in` (set_material_lane; its other arrays are
/// overwritten): per lane into `out` the diffuse and specular illuminate_packet gives, the same bits. All lanes
/// share `normalization`.
void illuminate_prepared(int points, const PreparedPoint* prepared, LobeNormalization normalization,
                         const LightSampleLanes& sample, ReflectionLanes& in, ReflectionLanesResult& out);

/// The shading normal the mode uses at the hit itself (face normal for flat shading).
inline Vec3 mode_normal(const SurfacePoint& sp, ShadingMode mode) {
  return mode == ShadingMode::flat ? sp.geometric_normal : sp.shading_normal;
}

/// Shadow rays per pixel sample for `light`: its shadow_samples for a light with an extent, else 1.
int shadow_ray_count(const Light& light);

/// The [0,1)² point that picks shadow ray j (of `count`) of pixel (x, y)'s sample s on light `light_index`
/// (a point of an area light, a direction in the sun's disc): one Owen-scrambled Sobol sequence per pixel
/// and light, continued across the pixel's samples; the centre (0.5, 0.5) for a light without extent.
Vec2 shadow_sample_point(const Light& light, int count, uint32_t x, uint32_t y, uint32_t s, int j,
                         uint32_t light_index, uint32_t seed);

/// shadow_sample_point() of rays j0 .. j0 + n − 1 (n ≤ kMaxLanes) of one pixel sample, into u[0 .. n): the same
/// points, computed together.
void shadow_sample_points(const Light& light, int count, uint32_t x, uint32_t y, uint32_t s, int j0, int n,
                          uint32_t light_index, uint32_t seed, Vec2* u);

/// The shadow ray from the hit towards the light sample `ls` (seen from sp.position): it starts off the
/// surface (shadow_ray_origin) and ends just short of the light's sample point; to infinity for distant lights.
Ray shadow_ray(const SurfacePoint& sp, const LightSample& ls);

/// The same from the hit's position and the ray's origin (shadow_ray_origin of the hit towards ls.to_light).
Ray shadow_ray(Vec3 position, Vec3 origin, const LightSample& ls);

/// One light's share of one lane's sample.
struct LightResult {
  Color diffuse{0.0f};
  Color specular{0.0f};
  float visibility = 0.0f;          ///< fraction of the light's shadow samples that reach it
  uint32_t occluder = kNoId;  ///< object id of the nearest blocker
  float occluder_distance = kInfinity;
};

/// One light's shares of a packet's lanes, structure of arrays (LightResult's fields, [channel][lane]), so that
/// shading and the per-light layers read and write whole lanes at once.
template <int W>
struct LightLanes {
  float diffuse[3][W];
  float specular[3][W];
  float visibility[W];
  uint32_t occluder[W];
  float occluder_distance[W];

  LightResult at(int lane) const {
    return {{diffuse[0][lane], diffuse[1][lane], diffuse[2][lane]},
            {specular[0][lane], specular[1][lane], specular[2][lane]},
            visibility[lane],
            occluder[lane],
            occluder_distance[lane]};
  }
};

/// The hits of one packet, ready to shade. Construct it value-initialised (`ShadingBatch<16> batch{};`): the
/// shadow-ray starts are computed for every lane at once, so inactive lanes must hold set values (zeros, or an
/// earlier packet's records).
template <int W>
struct ShadingBatch {
  LaneMask<W> active;         ///< lanes that hit a surface
  SurfaceLanes surface;       ///< lanes [0, W)
  uint32_t pixel_x[W], pixel_y[W];
  uint32_t sample_index[W];   ///< which pixel sample (shadow patterns continue across samples)
};

/// Shaded values of one packet, structure of arrays ([channel][lane]), so that shading writes whole lanes at once.
/// `lights` (optional) receives one LightLanes per light of the scene.
template <int W>
struct ShadedBatch {
  float color[3][W];     ///< ambient + emission + Σ lights
  float ambient[3][W];
  float emission[3][W];
  float albedo[3][W];
  LightLanes<W>* lights = nullptr;

  Color color_at(int lane) const { return {color[0][lane], color[1][lane], color[2][lane]}; }
  Color ambient_at(int lane) const { return {ambient[0][lane], ambient[1][lane], ambient[2][lane]}; }
  Color emission_at(int lane) const { return {emission[0][lane], emission[1][lane], emission[2][lane]}; }
  Color albedo_at(int lane) const { return {albedo[0][lane], albedo[1][lane], albedo[2][lane]}; }
};

/// What shading gives a point of a material before any light: the reflection parameters under the shading options
/// and the unlit terms (ambient_reflection of ka, the emission, the albedo).
struct MaterialTerms {
  ReflectionParams params;
  Color ambient{0.0f}, emission{0.0f}, albedo{0.0f};
};

/// Everything shading reads that does not change during a render.
struct ShadingContext {
  const Scene* scene = nullptr;
  const Accel* accel = nullptr;
  Viewer viewer;
  ShadingOptions options;
  uint32_t seed = 0;
  bool trace_every_light = false;  ///< AOVs want visibility even where a light contributes nothing
  bool find_occluders = false;     ///< closest-hit shadow queries, to name the occluder
  /// The terms of each untextured material of the scene, which are the same at every point (entries of textured
  /// materials are unused): prepare_uniform_terms() sets them once. Empty: shading evaluates them per packet.
  std::vector<MaterialTerms> uniform_terms;
  /// The sample of each of the scene's lights that is the same from every point (is_uniform: a sun without a disc;
  /// other lights' entries are unused), set by prepare_uniform_terms(). Empty: shading samples them per packet.
  std::vector<LightSample> uniform_light_samples;
};

/// The terms of `material` (of context.scene) at the uvs `uv` (TEXCOORD_0 and _1) under context.options.
MaterialTerms material_terms(const ShadingContext& context, const Material& material, const Vec2 uv[2]);

/// Fills context.uniform_terms and context.uniform_light_samples for context.scene's materials and lights and
/// context.options (call after setting both, and again after changing a light of the scene).
void prepare_uniform_terms(ShadingContext& context);

/// Shades the active lanes of a packet. Inactive lanes of `out` and of its `lights` entries are left untouched.
template <int W>
void shade_packet(const ShadingContext& context, const ShadingBatch<W>& batch, ShadedBatch<W>& out,
                  uint64_t& shadow_rays);

extern template void shade_packet<8>(const ShadingContext&, const ShadingBatch<8>&, ShadedBatch<8>&, uint64_t&);
extern template void shade_packet<16>(const ShadingContext&, const ShadingBatch<16>&, ShadedBatch<16>&, uint64_t&);

}  // namespace phongrt
