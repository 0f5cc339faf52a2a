// phongrt/render.h — renders a scene into a Film: tiles over TBB, packets of W camera rays per block of
// pixels, deterministic per-pixel sample patterns (an image is bit-identical for any thread count).
// The library never prints: progress goes to a callback.
#pragma once

#include "phongrt/accel.h"
#include "phongrt/camera.h"
#include "phongrt/film.h"
#include "phongrt/scene.h"
#include "phongrt/shading.h"
#include "phongrt/surface.h"

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>

namespace phongrt {

/// How samples are spread over a pixel. Both weigh samples equally: the Gaussian draws its offsets
/// from the filter itself (filter importance sampling), so no sample leaks into a neighbour's tile.
enum class PixelFilter { box, gaussian };

struct RenderProgress {
  size_t tiles_done = 0;
  size_t tiles_total = 0;
  double elapsed_seconds = 0.0;
};

struct RenderStats {
  uint64_t primary_rays = 0;
  uint64_t shadow_rays = 0;
  double seconds = 0.0;
  int packet_width = 0;
  int threads = 0;
  bool cancelled = false;  ///< stopped early by RenderOptions::cancel: the film is incomplete
};

struct RenderOptions {
  int width = 960;
  int height = 540;
  int spp = 1;                      ///< samples per pixel; 1 = exactly the pixel centre
  PixelFilter filter = PixelFilter::box;
  float gaussian_sigma = 0.5f;      ///< pixels; the Gaussian is truncated at 3σ
  ShadingOptions shading;
  uint32_t seed = 0;
  int threads = 0;                  ///< 0 = every hardware thread
  /// Tiles are tile_size × tile_size pixels (the image's last row and column of tiles may be cut). 64, as OSPRay's:
  /// a tile's film rows go to memory as runs of 64 pixels, which 1920×1080 frames with every AOV write 3–13% faster
  /// than runs of 16 (docs/performance.md, thirty-fourth session).
  int tile_size = 64;
  int packet_width = 0;             ///< 8 or 16; 0 = the CPU's native width
  std::optional<Color> background;  ///< overrides the scene's background colour
  AovSet aovs;
  std::function<void(const RenderProgress&)> progress;  ///< called at most every progress_interval and at the end
  double progress_interval_seconds = 0.1;               ///< 0: after every tile
  /// Set it to stop: tiles not begun are skipped, tiles in flight stop at their next group of packets (and are not
  /// reported done in tile_state).
  const std::atomic<bool>* cancel = nullptr;
  /// Optional per-tile state (tile_count() entries, row-major): tiles already 1 are skipped (the film holds
  /// them, e.g. from a checkpoint); each finished tile is set to 1 after its pixels are written (release
  /// order), so a reader that sees a 1 (acquire) may copy that tile's pixels.
  std::vector<uint8_t>* tile_state = nullptr;
};

/// Number of tiles render() splits an image into for these options.
size_t tile_count(const RenderOptions& options);

/// Where pixel sample s of pixel (x, y) lies inside the pixel, in [0,1)² (its centre with one sample per pixel):
/// the render's camera ray for it goes through film point (x, y) + this offset.
Vec2 pixel_sample_offset(const RenderOptions& options, uint32_t x, uint32_t y, uint32_t s);

/// What a camera sample sees: the instance and triangle it hits, where (barycentrics u, v as Embree's:
/// P = (1−u−v)·p0 + u·p1 + v·p2) and at what depth t (camera-space, along −Z). instance = kNoId: nothing.
struct PrimaryHit {
  uint32_t instance = kNoId;
  uint32_t primitive = 0;
  float u = 0.0f, v = 0.0f, t = 0.0f;
};

/// The primary hits of every sample of an image, [(y·width + x)·spp + s]: traced once, shaded many times
/// (a sun study), or produced by the rasterizer instead of rays.
struct PrimaryHits {
  int width = 0, height = 0, spp = 0;
  std::vector<PrimaryHit> hits;
  /// Optionally the hits' surface records too (same order; entries of misses are unused): shading then
  /// skips make_surface_point. About 200 bytes per sample.
  std::vector<SurfacePoint> surfaces;

  const PrimaryHit& at(int x, int y, int s) const {
    return hits[(static_cast<size_t>(y) * width + x) * spp + s];
  }
};

/// Largest accepted image side and pixel count (a film is about 16 bytes per pixel without AOVs).
inline constexpr int kMaxImageSide = 1 << 16;
inline constexpr int64_t kMaxImagePixels = int64_t(1) << 28;

/// Throws Error when `options` cannot be rendered (non-positive or absurd sizes, spp < 1, ...).
void validate_render_options(const RenderOptions& options);

/// Renders `scene` seen by `camera`. `accel` must have been built from `scene`.
Film render(const Scene& scene, const Accel& accel, const Camera& camera, const RenderOptions& options,
            RenderStats* stats = nullptr);

/// The same, into `film`, whose buffers are reused when they already fit (frames of an animation or a
/// study): every pixel of every AOV the options ask for is overwritten.
void render(const Scene& scene, const Accel& accel, const Camera& camera, const RenderOptions& options, Film& film,
            RenderStats* stats = nullptr);

/// Traces the primary rays of `options` (same samples as render()) and keeps their hits, and with
/// `keep_surfaces` their surface records.
PrimaryHits trace_primary_hits(const Scene& scene, const Accel& accel, const Camera& camera,
                               const RenderOptions& options, bool keep_surfaces = false);

/// Shades given primary hits instead of tracing camera rays; everything else is render()'s. `accel` may be
/// null when no shadow or AO ray is traced. The hits' size and spp must match the options.
void render_hits(const Scene& scene, const Accel* accel, const Camera& camera, const RenderOptions& options,
                 const PrimaryHits& hits, Film& film, RenderStats* stats = nullptr);

}  // namespace phongrt
