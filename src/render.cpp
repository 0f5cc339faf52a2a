// render.cpp — the render loop: tiles over TBB, each rendered by the tile kernel (render_kernels.inc) in the
// instruction set best_isa() names.
#include "phongrt/render.h"

#include "phongrt/error.h"
#include "phongrt/sampling.h"
#include "huge_pages.h"
#include "isa_target.h"
#include "prefetch.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <algorithm>
#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>
#include <type_traits>

namespace phongrt {
namespace {

using Clock = std::chrono::steady_clock;

// One plane of a film layer (one light's, for the per-light layers) and the same plane of the tile kernel's stage:
// where each starts, and the bytes of one pixel's value.
struct StagedPlane {
  char* film;
  const char* stage;
  size_t value_bytes;
};

// Per-thread scratch memory, allocated once per render and reused for every tile. The stage is a tile's own film,
// every layer, tile × tile pixels (row stride `tile` for any tile width): its sample sums, averaged in place, or at
// one sample its values; the tile kernel streams it out to the frame's film (each film pixel is written exactly
// once, so films need no clearing).
struct Scratch {
  Film stage;
  std::vector<StagedPlane> planes;  // the frame film's planes and the stage's, in the same order
  std::vector<float> occluder_distance;  // [light · tile² + pixel]: of the nearest occluder so far
  std::vector<float> centre_distance;    // [tile pixel]: distance of its data sample to the centre
  std::vector<LightLanes<8>> light_lanes_8;    // [light]: shade_packet's per-light results, packets of 8
  std::vector<LightLanes<16>> light_lanes_16;  // the same, packets of 16
  uint64_t primary_rays = 0, shadow_rays = 0;
  size_t tiles = 0;  // tiles this thread rendered (the shared count is kept only for a progress callback)

  Scratch() = default;
  Scratch(Scratch&&) = default;  // keeps the buffers, so `planes` still points into `stage`
  Scratch(const Scratch&) = delete;  // would not

  template <int W>
  std::vector<LightLanes<W>>& light_lanes() {
    if constexpr (W == 8) {
      return light_lanes_8;
    } else {
      return light_lanes_16;
    }
  }
};

Scratch make_scratch(Film& film, int tile) {
  const AovSet aovs = film.aovs;
  const size_t lights = film.light_count;
  const size_t n = static_cast<size_t>(tile) * tile;
  Scratch s;
  s.stage = make_film(tile, tile, aovs, lights);
  for_each_layer(film, [&](auto layer, size_t count) {
    auto& to = film.*layer;
    const auto& from = s.stage.*layer;
    const size_t planes = to.empty() ? 0 : count;  // (a film that only records hits has no layers)
    for (size_t l = 0; l < planes; ++l) {
      s.planes.push_back({reinterpret_cast<char*>(&to[l * film.pixel_count()]),
                          reinterpret_cast<const char*>(&from[l * s.stage.pixel_count()]), sizeof(to[0])});
    }
  });
  if (aovs.has(Aov::light_occluder)) s.occluder_distance.resize(n * lights);
  s.centre_distance.resize(n);
  if (aovs.any_per_light()) {  // value-initialised: the block sums read the entries of lanes that hit nothing
    s.light_lanes_8.resize(lights);
    s.light_lanes_16.resize(lights);
  }
  return s;
}

struct Job {
  const Scene& scene;
  const Accel* accel;          // null: no rays at all (shading given hits without shadows)
  const PrimaryHits* hits;     // given primary hits, or null: trace camera rays
  PrimaryHits* record;         // where to store the primary hits (trace_primary_hits), or null
  const RenderOptions& options;
  CameraRays camera;
  ShadingContext shading;
  Film* film;                  // null: only record hits
  Color background;
  bool prefetch_hits = true;   // prefetch the hit records' mesh data (not for meshes that stay in the caches)
};

// Whether the meshes' data a hit record reads (index rows, positions, normals, uvs) is more than 16 MiB: below that
// it stays in the last-level cache of current server CPUs (32 MiB a Zen 4/5 CCD) between frames, the row loads of a
// packet's sixteen lanes overlap its misses, and the tile kernel's software prefetch of the index rows only costs
// time. (The bound is a constant: inside a VM the C library reports the host's whole L3, 508 MiB on this one.)
// Measured (docs/performance.md, twenty-fifth and thirtieth sessions), without the prefetch: BoxTextured and Duck
// (kilobytes) 3.5% and 2.4% faster, SheenCloth (3 MB) 0.3-1% slower then and the same now, the hall (7 MB) 1.5% then
// and 2.3% now faster; the terrain and the spheres of 1M triangles (24 MB each) 2.1% and 0.6% then, 2.0% and 0.8% now
// slower.
bool meshes_outgrow_the_caches(const Scene& scene) {
  constexpr size_t kCacheBytes = size_t{16} << 20;
  size_t bytes = 0;
  for (const Mesh& mesh : scene.meshes) {
    bytes += mesh.indices.size() * sizeof(uint32_t) + mesh.positions.size() * sizeof(Vec3) +
             mesh.normals.size() * sizeof(Vec3) + (mesh.uvs[0].size() + mesh.uvs[1].size()) * sizeof(Vec2);
    if (bytes > kCacheBytes) return true;
  }
  return false;
}

// Where in its pixel a sample with the pattern's point u lies, for the pixel filter (pixel_sample_offset's second
// half).
Vec2 filtered_offset(const RenderOptions& options, Vec2 u) {
  if (options.filter == PixelFilter::box) return u;
  // Truncated isotropic Gaussian by inverting its radial CDF 1 − exp(−r²/2σ²) on [0, 3σ].
  const float sigma = options.gaussian_sigma;
  const float tail = 1.0f - std::exp(-4.5f);  // CDF at r = 3σ
  const float r = sigma * std::sqrt(-2.0f * std::log(1.0f - u.x * tail));
  const float phi = 2.0f * kPi * u.y;
  return Vec2(0.5f) + r * Vec2(std::cos(phi), std::sin(phi));
}

// Sets v's first n values to `value`. A Vec3 or Vec4 of equal components (every use: zeros) goes as the layer's
// floats, which the compiler fills by vector stores; std::fill of a glm vector stores one float at a time, and at
// several samples per pixel clearing a tile's sums that way was about a tenth of the tile kernel's profile.
template <typename T, typename A>
void fill_prefix(std::vector<T, A>& v, size_t n, T value) {
  if (v.empty()) return;
  if constexpr (std::is_same_v<T, Vec3> || std::is_same_v<T, Vec4>) {
    if (value == T(value.x)) return static_cast<void>(std::fill_n(&v[0].x, n * T::length(), value.x));
  }
  std::fill(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n), value);
}

// Where the samples of a whole block go, as pointers to the first pixel's floats (or ids) of each layer, null where
// absent: the tile's stage, or, at one sample per pixel without AOVs, the film itself.
struct BlockLayers {
  float* beauty = nullptr;  // (R, G, B, coverage) per pixel
  float *ambient = nullptr, *emission = nullptr, *albedo = nullptr;  // (R, G, B) per pixel
  float *light_diffuse = nullptr, *light_specular = nullptr, *light_visibility = nullptr;
  float* occluder_distance = nullptr;  // of the nearest occluder so far (the sums only)
  uint32_t* light_occluder = nullptr;
  size_t row = 0;    // pixels from one row to the next
  size_t light = 0;  // pixels from one light's layer to the next
};

template <typename T, typename A>
float* floats_of(std::vector<T, A>& layer) {
  if constexpr (std::is_same_v<T, float>) {
    return layer.empty() ? nullptr : layer.data();
  } else {
    return layer.empty() ? nullptr : &layer[0].x;
  }
}

BlockLayers film_layers(Film& f, float* occluder_distance = nullptr) {
  return {floats_of(f.beauty),           floats_of(f.ambient),
          floats_of(f.emission),         floats_of(f.albedo),
          floats_of(f.light_diffuse),    floats_of(f.light_specular),
          floats_of(f.light_visibility), occluder_distance,
          f.light_occluder.empty() ? nullptr : f.light_occluder.data(),
          static_cast<size_t>(f.width),  f.pixel_count()};
}

BlockLayers stage_layers(Scratch& s) { return film_layers(s.stage, floats_of(s.occluder_distance)); }

}  // namespace
}  // namespace phongrt

// The tile kernel, once per instruction set (isa_kernels.h).
#define PHONGRT_KERNELS_FILE "render_kernels.inc"
#include "isa_kernels.h"

namespace phongrt {

Vec2 pixel_sample_offset(const RenderOptions& options, uint32_t x, uint32_t y, uint32_t s) {
  if (options.spp == 1) return Vec2(0.5f);
  return filtered_offset(options, sobol_owen_2d(s, pattern_seed(x, y, SampleDimension::pixel, 0, options.seed)));
}

void validate_render_options(const RenderOptions& options) {
  const auto fail = [](const std::string& what) { throw Error("", "render options", what); };
  if (options.width < 1 || options.height < 1 || options.width > kMaxImageSide || options.height > kMaxImageSide) {
    fail("image size " + std::to_string(options.width) + "x" + std::to_string(options.height) +
         " is outside 1.." + std::to_string(kMaxImageSide) + " per side");
  }
  if (int64_t(options.width) * options.height > kMaxImagePixels) {
    fail("image of " + std::to_string(int64_t(options.width) * options.height) + " pixels exceeds the limit of " +
         std::to_string(kMaxImagePixels));
  }
  if (options.spp < 1 || options.spp > (1 << 16)) fail("samples per pixel must be between 1 and 65536");
  if (options.tile_size < 4 || options.tile_size > 1024) fail("tile size must be between 4 and 1024");
  if (options.threads < 0) fail("thread count must not be negative");
  if (options.packet_width != 0 && options.packet_width != 8 && options.packet_width != 16) {
    fail("packet width must be 8 or 16");
  }
  if (!(options.gaussian_sigma > 0.0f) || options.gaussian_sigma > 8.0f) fail("gaussian sigma must be in (0, 8] pixels");
  if (options.shading.ao_samples < 0 || options.shading.ao_samples > 4096) fail("ao samples must be in 0..4096");
  if (!(options.shading.ao_distance > 0.0f) || !std::isfinite(options.shading.ao_distance)) {
    fail("ao distance must be a positive finite length");
  }
  if (options.shading.shininess && !(*options.shading.shininess >= 0.0f && *options.shading.shininess < 1e6f)) {
    fail("shininess must be in [0, 1e6)");
  }
}

namespace {

// The tile kernel in the form `isa` names. False: the render was cancelled before the tile was done.
template <int W>
bool render_tile(Isa isa, const Job& job, int x0, int y0, int x1, int y1, Scratch& scratch) {
#if PHONGRT_AVX512_KERNELS
  if (isa == Isa::avx512) return avx512_kernels::render_tile<W>(job, x0, y0, x1, y1, scratch);
#endif
  (void)isa;
  return baseline_kernels::render_tile<W>(job, x0, y0, x1, y1, scratch);
}

// The one driver behind render(), render_hits() and trace_primary_hits(): tiles over TBB.
void run_tiles(const Scene& scene, const Accel* accel, const Camera& camera, const RenderOptions& options,
               const PrimaryHits* hits, PrimaryHits* record, Film* film, RenderStats* stats) {
  validate_render_options(options);
  // Embree must never see an invalid ray: the camera is checked like any input.
  validate_camera(camera, "", "render camera '" + camera.name + "'");
  const auto start = Clock::now();
  Film dummy;  // recording hits only: no film to fill
  if (film) {
    if (film->width != options.width || film->height != options.height || film->aovs.bits != options.aovs.bits ||
        film->light_count != scene.lights.size() || film->beauty.size() != film->pixel_count()) {
      *film = make_film(options.width, options.height, options.aovs, scene.lights.size());
    }
  } else {
    dummy.width = options.width;
    dummy.height = options.height;
    film = &dummy;
  }

  Job job{scene, accel, hits, record, options, prepare_camera(camera, options.width, options.height), {}, film,
          options.background.value_or(scene.background)};
  job.shading.scene = &scene;
  job.shading.accel = accel;
  job.shading.viewer = viewer_of(job.camera);
  job.shading.options = options.shading;
  job.shading.seed = options.seed;
  job.shading.trace_every_light = options.aovs.has(Aov::light_visibility) || options.aovs.has(Aov::light_occluder);
  job.shading.find_occluders = options.aovs.has(Aov::light_occluder);
  prepare_uniform_terms(job.shading);
  job.prefetch_hits = meshes_outgrow_the_caches(scene);

  const int width = options.packet_width ? options.packet_width : Accel::native_packet_width();
  const Isa isa = best_isa();
  const int tile = options.tile_size;
  const int tiles_x = (options.width + tile - 1) / tile, tiles_y = (options.height + tile - 1) / tile;
  const size_t tiles_total = static_cast<size_t>(tiles_x) * tiles_y;

  tbb::enumerable_thread_specific<Scratch> scratch(
      [&] { return make_scratch(*film, tile); });
  std::atomic<size_t> tiles_done{0};
  std::mutex progress_mutex;
  auto last_report = start;

  if (options.tile_state && options.tile_state->size() != tiles_total) {
    throw Error("", "render", "tile state has " + std::to_string(options.tile_state->size()) + " entries, the image " +
                                  std::to_string(tiles_total) + " tiles");
  }
  const auto tile_done = [&](size_t t) {
    return options.tile_state && std::atomic_ref<uint8_t>((*options.tile_state)[t]).load(std::memory_order_acquire);
  };
  const size_t already_done = static_cast<size_t>(
      options.tile_state ? std::count(options.tile_state->begin(), options.tile_state->end(), uint8_t(1)) : 0);
  tiles_done = already_done;

  const auto run_tile = [&](size_t t) {
    if (options.cancel && options.cancel->load(std::memory_order_relaxed)) return;
    if (tile_done(t)) return;
    const int tx = static_cast<int>(t % tiles_x), ty = static_cast<int>(t / tiles_x);
    const int x0 = tx * tile, y0 = ty * tile;
    const int x1 = std::min(x0 + tile, options.width), y1 = std::min(y0 + tile, options.height);
    Scratch& s = scratch.local();
    const bool finished = width == 16 ? render_tile<16>(isa, job, x0, y0, x1, y1, s)
                                      : render_tile<8>(isa, job, x0, y0, x1, y1, s);
    if (!finished) return;  // cancelled inside the tile: not done, its pixels are left to a resumed render
    if (options.tile_state) std::atomic_ref<uint8_t>((*options.tile_state)[t]).store(1, std::memory_order_release);
    ++s.tiles;
    if (options.progress) {
      // One count shared by the threads, only here: its cache line, written by both cores a tile at a time, cost a
      // 1920×1080 Duck frame (then 8160 tiles of 16 pixels, about 2.5 µs each) a few percent of its two-thread
      // speed-up.
      const size_t done = tiles_done.fetch_add(1) + 1;
      std::lock_guard lock(progress_mutex);
      const auto now = Clock::now();
      if (done == tiles_total ||
          std::chrono::duration<double>(now - last_report).count() >= options.progress_interval_seconds) {
        last_report = now;
        options.progress({done, tiles_total, std::chrono::duration<double>(now - start).count()});
      }
    }
  };

  tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, tiles_total, 1),
                      [&](const tbb::blocked_range<size_t>& range) {
                        for (size_t t = range.begin(); t != range.end(); ++t) run_tile(t);
                      },
                      tbb::simple_partitioner());
  });

  if (stats) {
    *stats = {};
    size_t done = already_done;
    for (const Scratch& s : scratch) {
      stats->primary_rays += s.primary_rays;
      stats->shadow_rays += s.shadow_rays;
      done += s.tiles;
    }
    stats->seconds = std::chrono::duration<double>(Clock::now() - start).count();
    stats->packet_width = width;
    stats->threads = arena.max_concurrency();
    stats->cancelled = done != tiles_total;
  }
}

}  // namespace

size_t tile_count(const RenderOptions& options) {
  const int tile = options.tile_size;
  return static_cast<size_t>((options.width + tile - 1) / tile) * static_cast<size_t>((options.height + tile - 1) / tile);
}

void render(const Scene& scene, const Accel& accel, const Camera& camera, const RenderOptions& options, Film& film,
            RenderStats* stats) {
  run_tiles(scene, &accel, camera, options, nullptr, nullptr, &film, stats);
}

Film render(const Scene& scene, const Accel& accel, const Camera& camera, const RenderOptions& options,
            RenderStats* stats) {
  Film film;
  render(scene, accel, camera, options, film, stats);
  return film;
}

PrimaryHits trace_primary_hits(const Scene& scene, const Accel& accel, const Camera& camera,
                               const RenderOptions& options, bool keep_surfaces) {
  validate_render_options(options);
  PrimaryHits hits;
  hits.width = options.width;
  hits.height = options.height;
  hits.spp = options.spp;
  resize_on_huge_pages(hits.hits, static_cast<size_t>(options.width) * options.height * options.spp);
  if (keep_surfaces) resize_on_huge_pages(hits.surfaces, hits.hits.size());
  run_tiles(scene, &accel, camera, options, nullptr, &hits, nullptr, nullptr);
  return hits;
}

void render_hits(const Scene& scene, const Accel* accel, const Camera& camera, const RenderOptions& options,
                 const PrimaryHits& hits, Film& film, RenderStats* stats) {
  if (hits.width != options.width || hits.height != options.height || hits.spp != options.spp ||
      hits.hits.size() != static_cast<size_t>(hits.width) * hits.height * hits.spp ||
      (!hits.surfaces.empty() && hits.surfaces.size() != hits.hits.size())) {
    throw Error("", "render", "the primary hits were made for another image size or sample count");
  }
  if (!accel && (options.shading.shadows || options.shading.ao_samples > 0)) {
    throw Error("", "render", "shadow or ambient-occlusion rays need an acceleration structure");
  }
  for (const PrimaryHit& h : hits.hits) {
    if (h.instance != kNoId && (h.instance >= scene.instances.size() ||
                                h.primitive >= mesh_of(scene, h.instance).triangle_count())) {
      throw Error("", "render", "a primary hit names a triangle the scene does not have");
    }
  }
  run_tiles(scene, accel, camera, options, &hits, nullptr, &film, stats);
}

}  // namespace phongrt
