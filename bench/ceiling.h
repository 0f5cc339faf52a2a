// ceiling.h — the throughput ceiling: the renderer's own rays (camera rays in 4×4 or 4×2 packets per tile of the
// render's size, each block's pixel samples in turn, then one shadow ray per hit facing the light) cast with bare
// Embree calls, with no surface records, no shading and no film. render / ceiling is what the renderer adds. With
// closest_hit_shadows the shadow queries are the all-AOV render's (the nearest occluder found, not any).
#pragma once

#include "phongrt/scene.h"

#include <cstdint>
#include <vector>

namespace phongrt::bench {

struct CeilingOptions {
  int width = 1920, height = 1080;
  int threads = 0;
  int packet_width = 16;
  int tile = 64;  ///< tile side in pixels: the render's (RenderOptions::tile_size)
  bool shadows = true;
  bool robust = true;
  bool compact = false;
  /// Shadow rays as closest-hit queries (rtcIntersect) instead of any-hit ones (rtcOccluded): the queries the render
  /// makes when the light.occluder AOV names each shadow's nearest caster. The all-AOV render's own ceiling.
  bool closest_hit_shadows = false;
  /// Samples per pixel. Above 1 the camera rays go through `offsets` (sample_offsets(): the renderer's pixel
  /// sample positions, computed beforehand so the ceiling's time is Embree's alone).
  int spp = 1;
  const std::vector<Vec2>* offsets = nullptr;
  /// Also measure how much of the trace is Embree's own: the CPU's time-stamp counter read around every Embree
  /// call and around every tile. Those reads cost time of their own, so a timed trace leaves this off and a
  /// separate trace gives the share.
  bool time_embree = false;
};

/// pixel_sample_offset() of every pixel sample of a width × height image at `spp` samples with the renderer's
/// default pixel filter and seed, at [(y · width + x) · spp + s].
std::vector<Vec2> sample_offsets(int width, int height, int spp);

struct CeilingResult {
  double build_seconds = 0.0;
  double trace_seconds = 0.0;
  uint64_t primary_rays = 0, shadow_rays = 0;
  /// With time_embree: the share of the tiles' time spent inside Embree's calls (0–1). The rest is the ceiling's
  /// own work: each lane's camera ray and shadow ray set up one by one, and the packets filled.
  double embree_share = 0.0;
  /// With time_embree: how many shadow rays were found blocked (the same for either kind of shadow query).
  uint64_t blocked_shadow_rays = 0;
};

/// A raw-Embree copy of the scene's geometry (built once, traced many times).
class CeilingScene {
 public:
  CeilingScene(const Scene& scene, const CeilingOptions& options);
  ~CeilingScene();
  CeilingScene(const CeilingScene&) = delete;
  CeilingScene& operator=(const CeilingScene&) = delete;

  /// Traces one frame of camera rays (and shadow rays to the scene's first light).
  CeilingResult trace(const Scene& scene, const Camera& camera, const CeilingOptions& options) const;
  double build_seconds() const { return build_seconds_; }

 private:
  void* device_ = nullptr;
  void* scene_ = nullptr;
  double build_seconds_ = 0.0;
};

}  // namespace phongrt::bench
