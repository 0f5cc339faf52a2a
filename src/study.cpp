// study.cpp — sun and shadow studies: the frame schedule, the sun light per frame, the render loop over
// cached primary hits, exact sun-hours tallies and their merge, the tallies' EXR and false-colour PNG, the
// sun table and the frames' file names.
#include "phongrt/study.h"

#include "phongrt/error.h"
#include "phongrt/legend.h"
#include "phongrt/scene_load.h"
#include "phongrt/shading.h"
#include "phongrt/version.h"
#include "huge_pages.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <fmt/core.h>
#include <nlohmann/json.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <set>
#include <span>
#include <type_traits>

namespace phongrt {
namespace {

using Clock = std::chrono::steady_clock;
using Json = nlohmann::ordered_json;

// A pixel's tally over every frame of the largest study stays below 2^32.
static_assert(uint64_t(kMaxStudySamplesPerPixel) * kMaxStudyFrames <= std::numeric_limits<uint32_t>::max());

[[noreturn]] void fail(const std::string& message) { throw Error("", "study options", message); }

bool finite_colour(Color c) { return is_finite(c) && c.r >= 0.0f && c.g >= 0.0f && c.b >= 0.0f; }

int64_t day_number(const CivilDate& d) { return days_from_civil(d.year, d.month, d.day); }

CivilDate date_of_day(int64_t day) {
  const CivilTime t = civil_from_utc(UtcTime{static_cast<double>(day) * 86400.0});
  return {t.year, t.month, t.day};
}

// Shadow rays per pixel sample that the sun gets (shading traces one for a sun without extent).
uint32_t sun_rays_per_sample(const StudyOptions& options) {
  return options.sun_angular_diameter_deg > 0.0 ? static_cast<uint32_t>(options.sun_shadow_samples) : 1u;
}

int study_days(const StudySchedule& s) {
  return static_cast<int>((day_number(s.last_date) - day_number(s.first_date)) / s.day_step + 1);
}

// 64-bit FNV-1a (Fowler, Noll, Vo): a stable hash of bytes, the same on every machine of one endianness.
struct Fnv1a {
  uint64_t h = 14695981039346656037ull;
  void add(const void* data, size_t n) {
    const auto* bytes = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < n; ++i) {
      h ^= bytes[i];
      h *= 1099511628211ull;
    }
  }
  template <typename T, typename A>
  void add_vector(const std::vector<T, A>& v) {
    const uint64_t n = v.size();
    add(&n, sizeof n);
    if (!v.empty()) add(v.data(), v.size() * sizeof(T));
  }
};

std::string hex64(uint64_t v) { return fmt::format("{:016x}", v); }

}  // namespace

AovSet study_frame_aovs(bool occluders) {
  AovSet aovs = AovSet::all();
  if (!occluders) aovs.bits &= ~(1u << static_cast<uint32_t>(Aov::light_occluder));
  return aovs;
}

void validate_study_options(const StudyOptions& o) {
  const SiteLocation& site = o.site;
  if (!(std::abs(site.latitude_deg) <= 90.0)) fail(fmt::format("latitude {} is outside [-90, 90] degrees", site.latitude_deg));
  if (!(std::abs(site.longitude_deg) <= 180.0)) {
    fail(fmt::format("longitude {} is outside [-180, 180] degrees", site.longitude_deg));
  }
  if (!std::isfinite(site.elevation_m) || site.elevation_m < -1000.0 || site.elevation_m > 10000.0) {
    fail("site elevation must be in [-1000, 10000] m");
  }
  const StudySchedule& s = o.schedule;
  validate_civil_time({s.first_date.year, s.first_date.month, s.first_date.day, 0, 0, 0.0}, "first date");
  validate_civil_time({s.last_date.year, s.last_date.month, s.last_date.day, 0, 0, 0.0}, "last date");
  if (day_number(s.last_date) < day_number(s.first_date)) fail("the last date is before the first date");
  if (s.day_step < 1 || s.day_step > 3660) fail("the day step must be 1..3660 days");
  if (day_number(s.last_date) - day_number(s.first_date) > 366 * 100) fail("a study may span at most 100 years");
  if (s.step_minutes < 1 || s.step_minutes > 1440) fail("the time step must be 1..1440 minutes");
  if (s.window == DayWindow::clock) {
    if (s.from_minutes < 0 || s.from_minutes >= 1440) fail("the start time must be 00:00..23:59");
    if (s.to_minutes < 0 || s.to_minutes >= 1440) fail("the end time must be 00:00..23:59");
    if (s.from_minutes > s.to_minutes) fail("the start time is after the end time");
  }
  if (o.slice.count < 1 || o.slice.count > kMaxStudyFrames || o.slice.index < 1 || o.slice.index > o.slice.count) {
    fail(fmt::format("frame slice {}/{} is not one of 1/n..n/n", o.slice.index, o.slice.count));
  }
  if (!(o.sun_angular_diameter_deg >= 0.0 && o.sun_angular_diameter_deg <= 20.0)) {
    fail("the sun's angular diameter must be in [0, 20] degrees (the real sun: 0.53)");
  }
  if (o.sun_shadow_samples < 1 || o.sun_shadow_samples > kMaxStudySamplesPerPixel) {
    fail(fmt::format("sun shadow samples must be 1..{}", kMaxStudySamplesPerPixel));
  }
  if (!(o.sun_intensity >= 0.0f && std::isfinite(o.sun_intensity))) fail("the sun's intensity must be finite and >= 0");
  if (!finite_colour(o.sun_color) || !finite_colour(o.sky_ambient)) fail("sun and sky colours must be finite and >= 0");
  if (!std::isfinite(o.north.north_deg) || std::abs(o.north.north_deg) > 360.0) fail("north must be in [-360, 360] degrees");
  if (o.zone.types.empty()) fail("the time zone has no local time type");
  validate_render_options(o.render);
  if (int64_t(o.render.spp) * sun_rays_per_sample(o) > kMaxStudySamplesPerPixel) {
    fail(fmt::format("spp x sun shadow samples = {} exceeds {}", int64_t(o.render.spp) * sun_rays_per_sample(o),
                     kMaxStudySamplesPerPixel));
  }
}

std::vector<StudyFrame> study_frames(const StudyOptions& options) {
  validate_study_options(options);
  const StudySchedule& s = options.schedule;
  const double half_step_s = 30.0 * s.step_minutes;
  // Refuse a schedule that could exceed the limit before computing any of it (sunrise to sunset: the whole
  // day's grid at most).
  const int64_t per_day = s.window == DayWindow::clock ? (s.to_minutes - s.from_minutes) / s.step_minutes + 1
                                                       : (1440 + s.step_minutes - 1) / s.step_minutes;
  if (int64_t(study_days(s)) * per_day > kMaxStudyFrames) {
    fail(fmt::format("the study could have {} frames, more than the {} allowed", int64_t(study_days(s)) * per_day,
                     kMaxStudyFrames));
  }
  std::vector<StudyFrame> frames;
  for (int64_t day = day_number(s.first_date); day <= day_number(s.last_date); day += s.day_step) {
    const CivilDate date = date_of_day(day);
    int first = s.from_minutes, last = s.to_minutes;
    // Sunrise to sunset: the day's grid, kept where a frame's interval overlaps [sunrise, sunset].
    double rise = -std::numeric_limits<double>::infinity(), set = std::numeric_limits<double>::infinity();
    if (s.window == DayWindow::sunrise_to_sunset) {
      const SunTimes times = sun_times(date, options.zone, options.site, options.solar);
      if (times.kind == DayKind::polar_night) continue;
      if (times.sunrise) rise = times.sunrise->unix_seconds;
      if (times.sunset) set = times.sunset->unix_seconds;
      first = 0;
      last = 1439;
    }
    for (int minute = first; minute <= last; minute += s.step_minutes) {
      const CivilTime local{date.year, date.month, date.day, minute / 60, minute % 60, 0.0};
      const ResolvedLocalTime resolved = resolve_local_time(options.zone, local);
      if (resolved.kind == LocalTimeKind::skipped) continue;  // the clocks never show it
      const double t = resolved.utc.unix_seconds;
      if (t + half_step_s <= rise || t - half_step_s >= set) continue;
      StudyFrame f;
      f.index = static_cast<int>(frames.size());
      f.local = local;
      f.utc = resolved.utc;
      f.utc_offset_seconds = utc_offset_seconds(options.zone, resolved.utc);
      f.sun = solar_position(resolved.utc, options.site, options.solar);
      f.sun_up = f.sun.above_horizon;
      frames.push_back(f);
    }
  }
  return frames;
}

std::vector<size_t> slice_frames(const std::vector<StudyFrame>& frames, const FrameSlice& slice) {
  if (slice.count < 1 || slice.index < 1 || slice.index > slice.count) fail("bad frame slice");
  std::vector<size_t> indices;
  for (size_t i = 0; i < frames.size(); ++i) {
    if (frames[i].index % slice.count == slice.index - 1) indices.push_back(i);
  }
  return indices;
}

Light study_sun_light(const StudyFrame& frame, const StudyOptions& options) {
  Light sun;
  sun.name = kStudySunName;
  sun.shape = DirectionalLight{sunlight_direction(frame.sun, options.north),
                               static_cast<float>(glm::radians(options.sun_angular_diameter_deg))};
  sun.color = options.sun_color;
  sun.intensity = options.sun_intensity;
  sun.attenuation = Attenuation::none;
  sun.shadow_samples = static_cast<int>(sun_rays_per_sample(options));
  sun.enabled = frame.sun_up;
  sun.cast_shadows = true;
  return sun;
}

void add_study_sun(Scene& scene, const StudyOptions& options) {
  StudyFrame noon;  // a placeholder until run_study sets each frame's sun
  noon.sun.elevation_deg = 90.0;
  if (!options.keep_lights) scene.lights.clear();
  scene.lights.insert(scene.lights.begin(), study_sun_light(noon, options));
}

Camera plan_view_camera(const Scene& scene, Vec3 centre, float half_height_m, const SceneNorth& north, int width,
                        int height) {
  if (!(half_height_m > 0.0f) || !std::isfinite(half_height_m) || !is_finite(centre) || width < 1 || height < 1) {
    fail("a plan view needs a finite centre and a positive size");
  }
  // True north and the zenith in scene coordinates, by the same convention as the sun's direction.
  SolarPosition on_horizon_north;
  const Vec3 to_north = direction_to_sun(on_horizon_north, north);
  const Vec3 up = north.up == UpAxis::z ? Vec3(0, 0, 1) : Vec3(0, 1, 0);
  const Bounds bounds = world_bounds(scene);
  // Above everything: the highest corner of the bounds along `up`, plus a metre.
  float top = glm::dot(centre, up);
  if (!bounds.empty()) top = std::max(top, std::max(glm::dot(bounds.lower, up), glm::dot(bounds.upper, up)));
  const Vec3 eye = centre + (top - glm::dot(centre, up) + 1.0f) * up;
  Camera camera = look_at(eye, eye - up, to_north, 1.0f);
  camera.name = "plan";
  camera.projection = Projection::orthographic;
  camera.ymag = half_height_m;
  camera.xmag = half_height_m * static_cast<float>(width) / static_cast<float>(height);
  return camera;
}

uint32_t visible_sample_count(float visibility, uint32_t samples) {
  const double scaled = static_cast<double>(visibility) * samples;
  const double count = std::nearbyint(scaled);
  // The film holds Σ_s (k_s · fl(1/shadow samples)) · fl(1/spp): a few float roundings of a whole count,
  // far below 0.01 of one sample for kMaxStudySamplesPerPixel samples (see test_study).
  if (!(std::abs(scaled - count) <= 0.01) || count < 0.0 || count > samples) {
    throw Error("", "study", fmt::format("visibility {} is not a whole number of {} shadow samples", visibility, samples));
  }
  return static_cast<uint32_t>(count);
}

double sun_hours(const SunHoursCounts& c, size_t p) {
  return static_cast<double>(c.sunlit[p]) * c.step_minutes / (60.0 * c.samples_per_pixel());
}

double shadow_hours(const SunHoursCounts& c, size_t p) {
  const uint64_t daylight_samples = uint64_t(c.covered[p]) * c.shadow_samples * c.sun_up_frames;
  return static_cast<double>(daylight_samples - c.sunlit[p]) * c.step_minutes / (60.0 * c.samples_per_pixel());
}

double daylight_hours(const SunHoursCounts& c) { return static_cast<double>(c.sun_up_frames) * c.step_minutes / 60.0; }

StudyFingerprint study_fingerprint(const Scene& scene, const std::string& scene_name, const Camera& camera,
                                   const StudyOptions& options, const std::vector<StudyFrame>& frames) {
  // The geometry and what decides occlusion (alpha, sides), not appearance.
  Fnv1a geometry;
  for (const Mesh& mesh : scene.meshes) {
    geometry.add_vector(mesh.positions);
    geometry.add_vector(mesh.indices);
  }
  for (const Instance& instance : scene.instances) {
    geometry.add(&instance.mesh, sizeof instance.mesh);
    geometry.add(&instance.world_from_object, sizeof instance.world_from_object);
  }
  for (const Mesh& mesh : scene.meshes) geometry.add(&mesh.material, sizeof mesh.material);
  for (const Material& m : scene.materials) {
    const int alpha_mode = static_cast<int>(m.alpha_mode);
    geometry.add(&alpha_mode, sizeof alpha_mode);
    geometry.add(&m.alpha, sizeof m.alpha);
    geometry.add(&m.alpha_cutoff, sizeof m.alpha_cutoff);
    geometry.add(&m.double_sided, sizeof m.double_sided);
  }
  // The frames' instants and whether the sun was up: this covers the zone, the dates and the times.
  Fnv1a instants;
  for (const StudyFrame& f : frames) {
    instants.add(&f.utc.unix_seconds, sizeof f.utc.unix_seconds);
    instants.add(&f.sun_up, sizeof f.sun_up);
  }
  const RenderOptions& r = options.render;
  const Mat4 m = rigid_camera_transform(camera.world_from_camera);
  Json cam = Json::array();
  for (int c = 0; c < 4; ++c) {
    for (int k = 0; k < 4; ++k) cam.push_back(m[c][k]);
  }
  Json j;
  j["phongrt"] = std::string(version());
  j["scene"] = scene_name;
  j["geometry_fnv1a"] = hex64(geometry.h);
  j["camera"] = {{"projection", camera.projection == Projection::perspective ? "perspective" : "orthographic"},
                 {"world_from_camera", cam}, {"yfov", camera.yfov_radians}, {"xmag", camera.xmag},
                 {"ymag", camera.ymag}, {"aspect", camera.aspect ? *camera.aspect : 0.0f},
                 {"znear", camera.znear}, {"zfar", camera.zfar}};
  j["image"] = {{"width", r.width}, {"height", r.height}, {"spp", r.spp},
                {"filter", r.filter == PixelFilter::box ? "box" : "gaussian"}, {"sigma", r.gaussian_sigma},
                {"seed", r.seed}, {"shading", static_cast<int>(r.shading.mode)}};
  j["site"] = {{"latitude_deg", options.site.latitude_deg}, {"longitude_deg", options.site.longitude_deg},
               {"elevation_m", options.site.elevation_m}, {"pressure_mbar", options.site.pressure_mbar},
               {"temperature_c", options.site.temperature_c}};
  j["solar"] = {{"refraction", options.solar.refraction}, {"delta_t_s", options.solar.delta_t_seconds},
                {"delta_ut1_s", options.solar.delta_ut1_seconds},
                {"horizon_refraction_deg", options.solar.horizon_refraction_deg}};
  j["zone"] = options.zone.name;
  const StudySchedule& s = options.schedule;
  j["schedule"] = {{"first_date", fmt::format("{:04d}-{:02d}-{:02d}", s.first_date.year, s.first_date.month, s.first_date.day)},
                   {"last_date", fmt::format("{:04d}-{:02d}-{:02d}", s.last_date.year, s.last_date.month, s.last_date.day)},
                   {"day_step", s.day_step},
                   {"window", s.window == DayWindow::clock ? "clock" : "sunrise_to_sunset"},
                   {"from_minutes", s.window == DayWindow::clock ? s.from_minutes : 0},
                   {"to_minutes", s.window == DayWindow::clock ? s.to_minutes : 0},
                   {"step_minutes", s.step_minutes}};
  j["frames"] = {{"count", frames.size()}, {"instants_fnv1a", hex64(instants.h)}};
  j["north"] = {{"up", options.north.up == UpAxis::z ? "z" : "y"}, {"north_deg", options.north.north_deg}};
  j["sun"] = {{"angular_diameter_deg", options.sun_angular_diameter_deg},
              {"shadow_samples", sun_rays_per_sample(options)}};
  j["keep_lights"] = options.keep_lights;
  StudyFingerprint fingerprint;
  fingerprint.description = j.dump();
  Fnv1a hash;
  hash.add(fingerprint.description.data(), fingerprint.description.size());
  fingerprint.hash = hash.h;
  return fingerprint;
}

SunShadowStart sun_shadow_start(const SurfacePoint& sp, ShadingMode mode) {
  // shadow_ray_origin() (surface.cpp) with the light's side left open: the lift, its guard and the offset's
  // length do not depend on the light.
  SunShadowStart start;
  start.lifted = lifted_position(sp);
  start.offset = shadow_offset(sp) * sp.geometric_normal;
  start.geometric_normal = sp.geometric_normal;
  start.facing_normal = mode_normal(sp, mode);
  return start;
}

Ray sun_shadow_ray(const SunShadowStart& start, Vec3 to_light) {
  // shadow_ray_origin adds (±offset)·Ng: negating a product is exact, so adding or subtracting the stored
  // product gives its bits; a distant light's ray has no end.
  Ray ray;
  ray.origin = glm::dot(start.geometric_normal, to_light) >= 0.0f ? start.lifted + start.offset
                                                                  : start.lifted - start.offset;
  ray.direction = to_light;
  ray.tfar = kInfinity;
  return ray;
}

namespace {

// Frames visit pixels in blocks of 4×4, as the render loop's packets do: nearby origins share more of the
// BVH's nodes (measured 8-15% faster than runs of 16 pixels along a row). A band, one row of blocks, is one
// task, so each pixel's tally and film pixels are written by one thread.
constexpr int kBlock = 4;

// Frames whose shadow rays are traced together (trace_sun_rays): measured 30-37% less CPU time than one frame
// at a time on the million-triangle scenes, a little more from 4 to 8 to 16. Frames with images under a hard
// sun keep their visibility, a byte per cached sample, until they are shaded: the group is smaller where that
// would take more than kVisibilityBytes (images of more than 4M samples).
constexpr int kFrameGroup = 16;
constexpr size_t kVisibilityBytes = size_t(64) << 20;

int band_count(int height) { return (height + kBlock - 1) / kBlock; }

// A pixel's samples: one, known to be covered (a cached sample's pixel), as a compile-time count.
using CoveredSample = std::integral_constant<int, 1>;
template <typename Samples>
constexpr bool kCoveredSample = std::is_same_v<Samples, CoveredSample>;

// The size of the next group of `remaining` frames, groups of at most `most` frames: as many groups as that takes,
// of sizes that differ by one at most (49 frames in groups of 16: 13, 12, 12, 12, not 16, 16, 16, 1: a frame
// alone shares no BVH nodes with others).
int next_group_size(int remaining, int most) {
  const int groups = (remaining + most - 1) / most;
  return (remaining + groups - 1) / groups;
}

// Calls block(x0, y0, x1, y1) for the blocks of band `band`, left to right.
template <typename F>
void for_each_block(int band, int width, int height, F&& block) {
  const int y0 = band * kBlock, y1 = std::min(y0 + kBlock, height);
  for (int x0 = 0; x0 < width; x0 += kBlock) block(x0, y0, std::min(x0 + kBlock, width), y1);
}

// What a frame reads of a cached sample that hit a surface, in visiting order: band, block, pixel (row by
// row), pixel sample.
struct CachedSample {
  SunShadowStart start;
  uint32_t pixel = 0;   // y · width + x
  uint32_t sample = 0;  // the pixel sample s
};

// The frame-independent part of a study's frames, computed once after the primary hits.
struct SunCache {
  std::vector<CachedSample> samples;
  std::vector<size_t> band_begin;  // band b's samples: [band_begin[b], band_begin[b + 1])
  // Only for frames re-shaded for the sun alone. A material sample as shade_packet evaluates it (untextured
  // materials share one entry each, as the same at every uv), per cached sample its entry and position (all
  // that Phong shading's illuminate() reads of a hit besides the shading normal, which is start's
  // facing_normal), per pixel sample whether it hit a surface, and what each of the scene's own lights (1, 2,
  // ...) adds to a cached sample's colour, [sample · own_lights + l − 1].
  struct Constants {
    ReflectionParams params;
    Color ka{0.0f}, emission{0.0f};
  };
  std::vector<Constants> constants;
  std::vector<uint32_t> constants_of;
  std::vector<Vec3> position;
  std::vector<uint8_t> covered;
  std::vector<Color> own_light_colour;
  size_t own_lights = 0;
  std::vector<uint8_t> own_enabled;  // a light switched off adds nothing to the colour, not even a zero
  // Only for a hard sun's frames (the same direction from every point): per packet of kMaxLanes consecutive
  // cached samples of a band (band b's packets from packet_begin[b], the last one of a band partly filled), its
  // `points` evaluation points as the reflection model reads them (prepare_lanes), [packet · points + e]; and
  // per cached sample its pixel (samples[c].pixel, without the rest of the record).
  std::vector<size_t> packet_begin;
  int points = 1;
  std::vector<PreparedPoint> prepared;
  std::vector<uint32_t> pixel_of;
};

// Bytes the cache takes per pixel sample (an upper bound), without (map only) or with the shading constants
// (and a group's visibility, a byte per frame), and under a hard sun (`points` > 0) its prepared points, `points`
// each, its pixel and whether the film's frame's sun reached it (a byte).
size_t cache_bytes_per_sample(bool shading, size_t own_lights, int points) {
  const size_t hard =
      points > 0 ? static_cast<size_t>(points) * sizeof(PreparedPoint) / kMaxLanes + sizeof(uint32_t) + 1 : 0;
  return sizeof(CachedSample) + (shading ? sizeof(SunCache::Constants) + sizeof(uint32_t) + sizeof(Vec3) + 1 +
                                               own_lights * sizeof(Color) + kFrameGroup + hard
                                         : 0);
}

// What the hits' surface records are rebuilt from: the scene, the hits, and the camera rays the render traced them
// with (its camera, prepared for the image, and its options).
struct PrimaryRays {
  const Scene& scene;
  const PrimaryHits& hits;
  CameraRays camera;
  const RenderOptions& options;
};

// The surface records of cached samples, for one thread walking them in order: the hits' kept records, or, where
// the study did not keep them, rebuilt kMaxLanes samples at a time as the render builds them (the same camera ray
// into make_surface_points: the same bits). Rebuilding one takes 30-40 ns of CPU; keeping it, 180 bytes.
class CachedSurfaces {
 public:
  CachedSurfaces(const PrimaryRays& rays, const SunCache& cache) : rays_(rays), cache_(cache) {}

  // Cached sample c's record. A rebuild covers c and the samples after it, before `end`.
  const SurfacePoint& at(size_t c, size_t end) {
    const CachedSample& cs = cache_.samples[c];
    const PrimaryHits& hits = rays_.hits;
    if (!hits.surfaces.empty()) return hits.surfaces[static_cast<size_t>(cs.pixel) * hits.spp + cs.sample];
    if (c < first_ || c >= first_ + count_) rebuild(c, std::min<size_t>(end - c, kMaxLanes));
    return points_[c - first_];
  }

 private:
  void rebuild(size_t c0, size_t n) {
    const PrimaryHits& hits = rays_.hits;
    const uint32_t width = static_cast<uint32_t>(hits.width);
    int32_t active[kMaxLanes] = {};
    uint32_t instance[kMaxLanes], primitive[kMaxLanes];
    Vec2 bary[kMaxLanes];
    Vec3 direction[kMaxLanes];
    for (size_t lane = 0; lane < n; ++lane) {
      const CachedSample& cs = cache_.samples[c0 + lane];
      const uint32_t x = cs.pixel % width, y = cs.pixel / width;
      const PrimaryHit& hit = hits.hits[static_cast<size_t>(cs.pixel) * hits.spp + cs.sample];
      active[lane] = -1;
      instance[lane] = hit.instance, primitive[lane] = hit.primitive;
      bary[lane] = Vec2(hit.u, hit.v);
      const Vec2 film = Vec2(static_cast<float>(x), static_cast<float>(y)) +
                        pixel_sample_offset(rays_.options, x, y, cs.sample);
      direction[lane] = generate_ray(rays_.camera, film).direction;
    }
    make_surface_points(rays_.scene, static_cast<int>(n), active, instance, primitive, bary, direction, lanes_);
    for (size_t lane = 0; lane < n; ++lane) points_[lane] = lanes_.point(static_cast<int>(lane));
    first_ = c0;
    count_ = n;
  }

  const PrimaryRays& rays_;
  const SunCache& cache_;
  size_t first_ = 0, count_ = 0;
  SurfaceLanes lanes_;
  SurfacePoint points_[kMaxLanes];
};

// Cached sample c's record and reflection parameters into lane `lane` of `lanes` and `params`, as
// illuminate_packet reads them. `hits` must hold surface records unless the mode is Phong.
void set_cached_lane(const SunCache& cache, const PrimaryHits& hits, ShadingMode mode, SurfaceLanes& lanes,
                     ReflectionParams* params, int lane, size_t c) {
  const CachedSample& cs = cache.samples[c];
  if (mode == ShadingMode::phong) {  // the hit's position and shading normal: all illuminate() reads in this mode
    for (int k = 0; k < 3; ++k) {
      lanes.position[k][lane] = cache.position[c][k];
      lanes.shading_normal[k][lane] = cs.start.facing_normal[k];
      lanes.geometric_normal[k][lane] = cs.start.geometric_normal[k];
    }
  } else {
    lanes.set(lane, hits.surfaces[static_cast<size_t>(cs.pixel) * hits.spp + cs.sample]);
  }
  params[lane] = cache.constants[cache.constants_of[c]].params;
}

// The cached samples' prepared points for a hard sun (SunCache::prepared), from the cache and `hits` (which
// must hold surface records unless the mode is Phong).
void prepare_sun_lanes(const PrimaryHits& hits, ShadingMode mode, const Viewer& viewer, tbb::task_arena& arena,
                       SunCache& cache) {
  const size_t bands = cache.band_begin.size() - 1;
  cache.points = evaluation_points(mode);
  cache.packet_begin.assign(bands + 1, 0);
  for (size_t b = 0; b < bands; ++b) {
    cache.packet_begin[b + 1] =
        cache.packet_begin[b] + (cache.band_begin[b + 1] - cache.band_begin[b] + kMaxLanes - 1) / kMaxLanes;
  }
  resize_on_huge_pages(cache.prepared, cache.packet_begin.back() * static_cast<size_t>(cache.points));
  resize_on_huge_pages(cache.pixel_of, cache.samples.size());
  for (size_t c = 0; c < cache.samples.size(); ++c) cache.pixel_of[c] = cache.samples[c].pixel;
  if (cache.constants.empty()) return;  // no samples
  arena.execute([&] {
    tbb::parallel_for(size_t(0), bands, [&](size_t b) {
      SurfaceLanes lanes{};
      ReflectionParams params[kMaxLanes];
      std::fill(params, params + kMaxLanes, cache.constants[0].params);  // one normalisation in every lane
      size_t p = cache.packet_begin[b];
      for (size_t c0 = cache.band_begin[b]; c0 < cache.band_begin[b + 1]; c0 += kMaxLanes, ++p) {
        const int n = static_cast<int>(std::min<size_t>(kMaxLanes, cache.band_begin[b + 1] - c0));
        int32_t active[kMaxLanes] = {};
        for (int lane = 0; lane < n; ++lane) {
          active[lane] = -1;
          set_cached_lane(cache, hits, mode, lanes, params, lane, c0 + static_cast<size_t>(lane));
        }
        prepare_lanes(active, lanes, params, viewer, mode, &cache.prepared[p * static_cast<size_t>(cache.points)]);
      }
    });
  });
}

// The cached samples' shadow-ray starts, from the hits' surface records (kept or rebuilt).
void cache_samples(const PrimaryRays& rays, ShadingMode mode, tbb::task_arena& arena, SunCache& cache) {
  const PrimaryHits& hits = rays.hits;
  const int bands = band_count(hits.height);
  const size_t spp = static_cast<size_t>(hits.spp);
  const auto covered = [&](size_t pixel, size_t s) { return hits.hits[pixel * spp + s].instance != kNoId; };
  // Count each band's samples, then fill the bands in parallel.
  cache.band_begin.assign(static_cast<size_t>(bands) + 1, 0);
  for (size_t pixel = 0; pixel < hits.hits.size() / spp; ++pixel) {
    const size_t band = pixel / static_cast<size_t>(hits.width) / kBlock;
    for (size_t s = 0; s < spp; ++s) cache.band_begin[band + 1] += covered(pixel, s) ? 1 : 0;
  }
  for (size_t b = 0; b < static_cast<size_t>(bands); ++b) cache.band_begin[b + 1] += cache.band_begin[b];
  resize_on_huge_pages(cache.samples, cache.band_begin.back());
  arena.execute([&] {
    tbb::parallel_for(0, bands, [&](int band) {
      size_t next = cache.band_begin[static_cast<size_t>(band)];
      for_each_block(band, hits.width, hits.height, [&](int x0, int y0, int x1, int y1) {
        for (int y = y0; y < y1; ++y) {
          for (int x = x0; x < x1; ++x) {
            const size_t pixel = static_cast<size_t>(y) * hits.width + x;
            for (size_t s = 0; s < spp; ++s) {
              if (!covered(pixel, s)) continue;
              cache.samples[next++] = {{}, static_cast<uint32_t>(pixel), static_cast<uint32_t>(s)};  // start below
            }
          }
        }
      });
      CachedSurfaces surfaces(rays, cache);
      const size_t end = cache.band_begin[static_cast<size_t>(band) + 1];
      for (size_t c = cache.band_begin[static_cast<size_t>(band)]; c < end; ++c) {
        cache.samples[c].start = sun_shadow_start(surfaces.at(c, end), mode);
      }
    });
  });
}

// The shading constants of the cached samples: materials as shade_packet evaluates them, and the colours
// of the scene's own lights (scene.lights[1..]), from shade_packet itself with the sun (light 0) switched off.
template <int W>
void cache_shading(Scene& scene, const Accel& accel, const PrimaryRays& rays, const RenderOptions& render,
                   const Viewer& viewer, tbb::task_arena& arena, SunCache& cache, uint64_t& shadow_rays) {
  const PrimaryHits& hits = rays.hits;
  const size_t n = cache.samples.size(), lights = scene.lights.size();
  const auto material_of = [&](size_t c) {
    const CachedSample& cs = cache.samples[c];
    const PrimaryHit& hit = hits.hits[static_cast<size_t>(cs.pixel) * hits.spp + cs.sample];
    return mesh_of(scene, hit.instance).material;  // as make_surface_points has it
  };
  cache.covered.resize(hits.hits.size());
  for (size_t i = 0; i < hits.hits.size(); ++i) cache.covered[i] = hits.hits[i].instance != kNoId ? 1 : 0;

  // Materials: one entry per untextured material, then one per textured sample (counted per band first).
  const auto evaluate = [&](const Material& material, const Vec2 uv[2]) {
    SunCache::Constants k;
    const MaterialSample m = evaluate_material(material, scene.textures, uv);
    reflection_params(material, m, render.shading, k.params);
    k.ka = m.ka;
    k.emission = m.emission;
    return k;
  };
  std::vector<uint32_t> uniform_entry(scene.materials.size(), 0);
  cache.constants.clear();
  for (size_t m = 0; m < scene.materials.size(); ++m) {
    if (!is_uniform(scene.materials[m])) continue;
    const Vec2 uv[2] = {Vec2(0.0f), Vec2(0.0f)};
    uniform_entry[m] = static_cast<uint32_t>(cache.constants.size());
    cache.constants.push_back(evaluate(scene.materials[m], uv));
  }
  const size_t bands = cache.band_begin.size() - 1;
  std::vector<size_t> textured_begin(bands + 1, 0);
  for (size_t b = 0; b < bands; ++b) {
    size_t textured = 0;
    for (size_t c = cache.band_begin[b]; c < cache.band_begin[b + 1]; ++c) {
      textured += is_uniform(scene.materials[material_of(c)]) ? 0 : 1;
    }
    textured_begin[b + 1] = textured_begin[b] + textured;
  }
  const size_t first_textured = cache.constants.size();
  resize_on_huge_pages(cache.constants, first_textured + textured_begin.back());
  resize_on_huge_pages(cache.constants_of, n);
  resize_on_huge_pages(cache.position, n);
  arena.execute([&] {
    tbb::parallel_for(size_t(0), bands, [&](size_t b) {
      size_t next = first_textured + textured_begin[b];
      CachedSurfaces surfaces(rays, cache);
      for (size_t c = cache.band_begin[b]; c < cache.band_begin[b + 1]; ++c) {
        const SurfacePoint& sp = surfaces.at(c, cache.band_begin[b + 1]);
        const Material& material = scene.materials[sp.material];
        cache.position[c] = sp.position;
        if (is_uniform(material)) {
          cache.constants_of[c] = uniform_entry[sp.material];
          continue;
        }
        cache.constants[next] = evaluate(material, sp.uv);
        cache.constants_of[c] = static_cast<uint32_t>(next++);
      }
    });
  });

  // The scene's own lights, as the render shades them.
  cache.own_lights = lights - 1;
  assign_on_huge_pages(cache.own_light_colour, n * cache.own_lights, Color(0.0f));
  cache.own_enabled.resize(cache.own_lights);
  for (size_t l = 1; l < lights; ++l) cache.own_enabled[l - 1] = scene.lights[l].enabled ? 1 : 0;
  if (!cache.own_lights) return;
  const Light sun = scene.lights[0];
  scene.lights[0].enabled = false;  // restored below (and run_study sets the sun of every frame anyway)
  ShadingContext context;
  context.scene = &scene;
  context.accel = &accel;
  context.viewer = viewer;
  context.options = render.shading;
  context.seed = render.seed;
  context.trace_every_light = true;  // the film has light.visibility layers, so the render traces them so
  prepare_uniform_terms(context);
  std::atomic<uint64_t> traced{0};
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const tbb::blocked_range<size_t>& range) {
      std::vector<LightLanes<W>> results(lights);
      ShadingBatch<W> batch{};  // zeros in lanes a packet leaves unset (shadow_starts reads every lane)
      ShadedBatch<W> shaded;
      shaded.lights = results.data();
      CachedSurfaces surfaces(rays, cache);
      uint64_t traced_here = 0;
      for (size_t c0 = range.begin(); c0 < range.end(); c0 += W) {
        const int lanes = static_cast<int>(std::min<size_t>(W, range.end() - c0));
        batch.active = {};
        for (int lane = 0; lane < lanes; ++lane) {
          const CachedSample& cs = cache.samples[c0 + lane];
          batch.active.lanes[lane] = -1;
          batch.surface.set(lane, surfaces.at(c0 + lane, range.end()));
          batch.pixel_x[lane] = cs.pixel % static_cast<uint32_t>(hits.width);
          batch.pixel_y[lane] = cs.pixel / static_cast<uint32_t>(hits.width);
          batch.sample_index[lane] = cs.sample;
        }
        shade_packet(context, batch, shaded, traced_here);
        for (int lane = 0; lane < lanes; ++lane) {
          for (size_t l = 1; l < lights; ++l) {
            const LightResult r = results[l].at(lane);
            cache.own_light_colour[(c0 + lane) * cache.own_lights + l - 1] = r.diffuse + r.specular;
          }
        }
      }
      traced += traced_here;
    });
  });
  scene.lights[0] = sun;
  shadow_rays += traced.load();
}

// Several frames' shadow rays towards their suns (enabled ones) from the cached samples: the sun's sample
// points, facing test and shadow rays exactly as shade_packet has them (shadow_sample_point, sample_light,
// mode_normal, shadow_ray: sun_shadow_ray is its bits), and nothing else: no material, no reflection model, no
// film. Each traced ray is told to `seen(f, pixel, shadow, visible)`: suns[f], the cached sample's pixel, the
// shadow sample's index c · rays + j (cached sample c, ray j), and whether it reaches the sun; a ray not
// traced (the sample faces away) is not told. Each frame forms its packets from the cached samples in order, as
// it would alone; the frames take turns sample by sample, so a frame's packet is traced next to the other
// frames' packets from the same origins, whose rays go nearly the same way and visit the same BVH nodes while
// they are still in cache. A band's samples are told from one thread. `band_done` is told the share of the
// bands done, from the threads that did them (concurrently, and not always in order). Returns false,
// part-way, when `cancelled()` turned true.
template <int W, typename Seen, typename Cancelled, typename Progress>
bool trace_sun_rays(const SunCache& cache, std::span<const Light> suns, const Accel& accel, int width,
                    uint32_t seed, int bands, tbb::task_arena& arena, const Seen& seen, const Cancelled& cancelled,
                    const Progress& band_done, uint64_t& shadow_rays) {
  // What one frame keeps while the band's samples go by: its sun, and the packet it is filling.
  struct FrameRays {
    RayPacket<W> packet;
    LaneMask<W> active;
    uint32_t pixel_of[W];
    size_t shadow_of[W];
    int lanes = 0;
    const Light* sun = nullptr;
    int rays = 1;
    bool soft = false;
    Vec3 hard_to_light{0.0f};
    LightSampleLanes directions;  // a soft sun's directions for up to kMaxLanes rays of a sample
  };
  std::atomic<uint64_t> traced_total{0};
  std::atomic<int> bands_done{0};
  std::atomic<bool> stopped{false};
  const auto band_rays = [&](int band) {
    if (stopped.load(std::memory_order_relaxed) || cancelled()) {
      stopped = true;
      return;
    }
    std::vector<FrameRays> frames(suns.size());
    for (size_t f = 0; f < suns.size(); ++f) {
      FrameRays& fr = frames[f];
      fr.sun = &suns[f];
      fr.rays = shadow_ray_count(suns[f]);
      fr.soft = is_area_light(suns[f]);
      // A distant light's sample does not depend on the point; without a disc, not on the sample point either.
      fr.hard_to_light = sample_light(suns[f], Vec3(0.0f), Vec2(0.5f)).to_light;
      // Then its rays differ in their origins alone: each lane's other fields are set here, once, and after each
      // query only tfar (which Embree sets to −∞ where the ray is blocked) again.
      if (!fr.soft) {
        const Ray ray = sun_shadow_ray(SunShadowStart{}, fr.hard_to_light);
        for (int lane = 0; lane < W; ++lane) fr.packet.set_ray(lane, ray);
      }
    }
    uint64_t traced = 0;
    const auto flush = [&](size_t f) {
      FrameRays& fr = frames[f];
      accel.occluded(fr.packet, fr.active);
      for (int lane = 0; lane < fr.lanes; ++lane) seen(f, fr.pixel_of[lane], fr.shadow_of[lane], !fr.packet.occluded(lane));
      traced += static_cast<uint64_t>(fr.lanes);
      fr.active = {};
      fr.lanes = 0;
    };
    int32_t all[kMaxLanes];
    std::fill(all, all + kMaxLanes, -1);
    const float origin[3][kMaxLanes] = {};
    Vec2 u[kMaxLanes];
    const size_t end = cache.band_begin[static_cast<size_t>(band) + 1];
    for (size_t c = cache.band_begin[static_cast<size_t>(band)]; c < end; ++c) {
      const CachedSample& cs = cache.samples[c];
      for (size_t f = 0; f < frames.size(); ++f) {
        FrameRays& fr = frames[f];
        if (!fr.soft) {
          if (!(glm::dot(cs.start.facing_normal, fr.hard_to_light) > 0.0f)) continue;  // as below
          const Ray ray = sun_shadow_ray(cs.start, fr.hard_to_light);
          const int lane = fr.lanes;
          fr.packet.org_x[lane] = ray.origin.x;
          fr.packet.org_y[lane] = ray.origin.y;
          fr.packet.org_z[lane] = ray.origin.z;
          fr.packet.tfar[lane] = ray.tfar;
          fr.active.lanes[lane] = -1;
          fr.pixel_of[lane] = cs.pixel;
          fr.shadow_of[lane] = c;
          if (++fr.lanes == W) flush(f);
          continue;
        }
        for (int j = 0; j < fr.rays; ++j) {
          Vec3 to_light = fr.hard_to_light;
          if (fr.soft) {
            const int lane = j % kMaxLanes;
            if (lane == 0) {
              const int n = std::min(kMaxLanes, fr.rays - j);
              shadow_sample_points(*fr.sun, fr.rays, cs.pixel % static_cast<uint32_t>(width),
                                   cs.pixel / static_cast<uint32_t>(width), cs.sample, j, n, 0, seed, u);
              sample_light_lanes(*fr.sun, n, all, origin, u, fr.directions);
            }
            to_light = Vec3(fr.directions.to_light[0][lane], fr.directions.to_light[1][lane],
                            fr.directions.to_light[2][lane]);
          }
          if (!(glm::dot(cs.start.facing_normal, to_light) > 0.0f)) continue;  // facing away: its own shadow
          fr.packet.set_ray(fr.lanes, sun_shadow_ray(cs.start, to_light));
          fr.active.lanes[fr.lanes] = -1;
          fr.pixel_of[fr.lanes] = cs.pixel;
          fr.shadow_of[fr.lanes] = c * static_cast<size_t>(fr.rays) + static_cast<size_t>(j);
          if (++fr.lanes == W) flush(f);
        }
      }
    }
    for (size_t f = 0; f < frames.size(); ++f) {
      if (frames[f].lanes) flush(f);
    }
    traced_total += traced;
    band_done(static_cast<double>(++bands_done) / bands);
  };
  arena.execute([&] { tbb::parallel_for(0, bands, band_rays); });
  shadow_rays += traced_total.load();
  return !stopped.load();
}

// One frame re-shaded for the sun alone into `film`, whose other layers (surface data, albedo, emission, the
// scene's own lights) a full render of the same hits already holds: beauty, ambient and the sun's layers,
// summed and averaged exactly as render_hits does (the colour: ambient + emission, then each light in turn;
// the pixel's samples in order, times 1/spp), from the sun's illuminate(), the cache, and for a hard sun
// `visible`: per cached sample, whether the sun's ray reaches it (trace_sun_rays; 0 where it was not traced),
// unread when the sun is off. A soft sun's shadow rays are traced here, each in the direction its illuminate()
// gives (sampling the disc once). A soft sun's sunlit samples are added to `sunlit` as they are counted; a hard
// sun's are its `visible` bytes (run_study tallies them). A hard sun's `film_lit` says per cached sample that the
// sun reached it in the frame `film` holds (or may have), and is updated to this frame; with `same_ambient` (this
// frame's ambient light is the film's frame's) a hard sun leaves a pixel as it is when no sun ray reaches it now
// or then. A hard sun's frames need the cache's prepared lanes (prepare_sun_lanes). `hits` must hold surface
// records unless the mode is Phong.
template <int W>
void shade_sun_frame(const SunCache& cache, const PrimaryHits& hits, const Light& sun, const uint8_t* visible,
                     const Accel& accel, const RenderOptions& render, const Viewer& viewer, Color background,
                     Color ambient_light, bool same_ambient, int bands, tbb::task_arena& arena, Film& film,
                     std::vector<uint8_t>& film_lit, std::vector<uint32_t>& sunlit, uint64_t& shadow_rays) {
  const int rays = shadow_ray_count(sun);
  const int spp = hits.spp;
  const size_t own = cache.own_lights;
  const ShadingMode mode = render.shading.mode;
  const float pixel_weight = 1.0f / static_cast<float>(spp), ray_weight = 1.0f / static_cast<float>(rays);
  const bool has_ambient = film.aovs.has(Aov::ambient), has_diffuse = film.aovs.has(Aov::light_diffuse);
  const bool has_specular = film.aovs.has(Aov::light_specular), has_visibility = film.aovs.has(Aov::light_visibility);
  // This frame's ambient and unlit colour of each material entry, as shade_packet forms them.
  std::vector<Color> ambient_of(cache.constants.size()), unlit_of(cache.constants.size());
  for (size_t k = 0; k < cache.constants.size(); ++k) {
    ambient_of[k] = ambient_reflection(cache.constants[k].ka, ambient_light, render.shading.normalization);
    unlit_of[k] = ambient_of[k] + cache.constants[k].emission;
  }
  // A pixel's sums into the film, its covered samples' records from cached sample c on (returns the next), and its
  // sunlit rays into `lit`: the colour as shade_packet forms it (ambient + emission, then each light in turn; the
  // samples in order, × 1/spp). add_sun(c, diffuse, specular, visibility, lit) adds cached sample c's sun: the
  // light and visibility summed over its rays (then × 1/rays here) and its sunlit rays.
  // `samples` is spp, or CoveredSample: one sample, a cached one (the hard sun's sums at one sample per pixel).
  Vec4* const beauty_layer = film.beauty.data();
  // Under the film's frame's ambient light the ambient layer is the film's already: the same sums of the same terms.
  Color* const ambient_layer = has_ambient && !same_ambient ? film.ambient.data() : nullptr;
  Color* const diffuse_layer = has_diffuse ? film.light_diffuse.data() : nullptr;  // light 0: the sun
  Color* const specular_layer = has_specular ? film.light_specular.data() : nullptr;
  float* const visibility_layer = has_visibility ? film.light_visibility.data() : nullptr;
  const auto sum_pixel = [&](size_t pixel, size_t c, const auto& add_sun, auto samples, uint32_t& lit) {
    Vec4 beauty(0.0f);
    Color ambient(0.0f), diffuse(0.0f), specular(0.0f);
    float visibility = 0.0f;
    lit = 0;
    for (int s = 0; s < samples; ++s) {
      if (!kCoveredSample<decltype(samples)> && !cache.covered[pixel * samples + s]) {
        beauty += Vec4(background, 0.0f);
        continue;
      }
      const uint32_t k = cache.constants_of[c];
      Color colour = unlit_of[k];
      Color sun_diffuse(0.0f), sun_specular(0.0f);
      float sun_visibility = 0.0f;
      if (sun.enabled) {
        add_sun(c, sun_diffuse, sun_specular, sun_visibility, lit);
        if (rays > 1) {  // as shade_packet: × 1 is skipped
          sun_diffuse *= ray_weight;
          sun_specular *= ray_weight;
          sun_visibility *= ray_weight;
        }
        colour += sun_diffuse + sun_specular;
      }
      for (size_t l = 0; l < own; ++l) {
        if (cache.own_enabled[l]) colour += cache.own_light_colour[c * own + l];
      }
      beauty += Vec4(colour, 1.0f);
      if (ambient_layer) ambient += ambient_of[k];
      diffuse += sun_diffuse;
      specular += sun_specular;
      visibility += sun_visibility;
      ++c;
    }
    beauty_layer[pixel] = beauty * pixel_weight;
    if (ambient_layer) ambient_layer[pixel] = ambient * pixel_weight;
    if (diffuse_layer) diffuse_layer[pixel] = diffuse * pixel_weight;
    if (specular_layer) specular_layer[pixel] = specular * pixel_weight;
    if (visibility_layer) visibility_layer[pixel] = visibility * pixel_weight;
    return c;
  };

  // A hard sun: one ray per sample, one direction. A band's packets of cached samples (SunCache::prepared) lit
  // lane-parallel where the sun arrives (illuminate_prepared); then the pixels' sums in the same order.
  if (!is_area_light(sun)) {
    // The sun as every lane sees it, as shade_packet samples it (once, ignoring the point and u).
    LightSampleLanes light{};
    if (sun.enabled) {
      int32_t all[kMaxLanes];
      std::fill(all, all + kMaxLanes, -1);
      const float origin[3][kMaxLanes] = {};
      Vec2 u[kMaxLanes];
      std::fill(u, u + kMaxLanes, Vec2(0.5f));
      sample_light_lanes(sun, kMaxLanes, all, origin, u, light);
    }
    const auto band_hard = [&](int band) {
      const size_t first = cache.band_begin[static_cast<size_t>(band)];
      const size_t end = cache.band_begin[static_cast<size_t>(band) + 1];
      // The packet of the sample the sums are at, lit when a sample of it is first found sunlit: the sums go
      // through the band's samples in order, so each packet is lit at most once.
      // The lanes' material terms are set where a lane's entry changes (most lanes keep theirs).
      ReflectionLanes in{};
      uint32_t material_of[kMaxLanes];
      std::fill(material_of, material_of + kMaxLanes, std::numeric_limits<uint32_t>::max());
      ReflectionLanesResult out;
      size_t lit_packet = std::numeric_limits<size_t>::max();
      const auto add_sun = [&](size_t c, Color& d, Color& sp, float& v, uint32_t& lit) {
        if (!visible[c]) return;
        const size_t packet = (c - first) / kMaxLanes;
        if (packet != lit_packet) {
          const size_t c0 = first + packet * kMaxLanes;
          const int n = static_cast<int>(std::min<size_t>(kMaxLanes, end - c0));
          for (int lane = 0; lane < n; ++lane) {
            const uint32_t k = cache.constants_of[c0 + static_cast<size_t>(lane)];
            if (k == material_of[lane]) continue;
            material_of[lane] = k;
            set_material_lane(in, lane, cache.constants[k].params);
          }
          const size_t p = cache.packet_begin[static_cast<size_t>(band)] + packet;
          illuminate_prepared(cache.points, &cache.prepared[p * static_cast<size_t>(cache.points)],
                              render.shading.normalization, light, in, out);
          lit_packet = packet;
        }
        const size_t lane = (c - first) % kMaxLanes;
        d += Color(out.diffuse[0][lane], out.diffuse[1][lane], out.diffuse[2][lane]);
        sp += Color(out.specular[0][lane], out.specular[1][lane], out.specular[2][lane]);
        v += 1.0f;
        ++lit;
      };
      // A pixel the sun reaches in none of its samples, now and in the film's frame, under the same ambient
      // light, keeps the film's values: the same sums of the same terms, and no sun. (A cached sample's pixel is
      // covered, and an uncovered one's values do not depend on the sun or the ambient light: it keeps them too.)
      const bool keep_dark = sun.enabled && same_ambient;
      uint32_t lit = 0;  // (a hard sun's sunlit samples are its visible bytes)
      if (spp == 1) {
        // A sample a pixel: packets of samples none of which the sun reaches, now or then, are passed over whole.
        for (size_t c0 = first; c0 < end; c0 += kMaxLanes) {
          const size_t c1 = std::min(end, c0 + kMaxLanes);
          if (keep_dark) {
            uint8_t reached = 0;
            for (size_t c = c0; c < c1; ++c) reached |= visible[c] | film_lit[c];
            if (!reached) continue;
          }
          for (size_t c = c0; c < c1; ++c) {
            sum_pixel(cache.pixel_of[c], c, add_sun, CoveredSample{}, lit);
          }
        }
      } else {
        size_t c = first;
        for_each_block(band, film.width, film.height, [&](int x0, int y0, int x1, int y1) {
          for (int y = y0; y < y1; ++y) {
            for (int x = x0; x < x1; ++x) {
              const size_t pixel = film.index(x, y);
              if (keep_dark) {
                size_t next = c;
                uint8_t reached = 0;
                for (int s = 0; s < spp; ++s) {
                  if (cache.covered[pixel * static_cast<size_t>(spp) + static_cast<size_t>(s)]) {
                    reached |= visible[next] | film_lit[next];
                    ++next;
                  }
                }
                if (!reached) {
                  c = next;
                  continue;
                }
              }
              c = sum_pixel(pixel, c, add_sun, spp, lit);
            }
          }
        });
      }
      // The film holds this frame now.
      for (size_t c = first; c < end; ++c) film_lit[c] = sun.enabled ? visible[c] : 0;
    };
    arena.execute([&] { tbb::parallel_for(0, bands, band_hard); });
    return;
  }

  // A soft sun: a band is done in chunks of blocks holding at most kChunkShadowSamples shadow samples: the
  // sun's light block by block, then the sums row by row (the film and tallies written in order).
  constexpr int kChunkShadowSamples = 1 << 14;
  const int samples_per_block = kBlock * kBlock * spp * rays;
  const int blocks_across = (film.width + kBlock - 1) / kBlock;
  const int chunk_width = kBlock * std::clamp(kChunkShadowSamples / samples_per_block, 1, blocks_across);
  std::atomic<uint64_t> traced_total{0};
  const auto band_pixels = [&](int band) {
    // The chunk's shadow samples, in order: blocks, covered pixel samples, then shadow rays j. Only those that
    // reach the sun are shaded: shade_packet adds nothing of the others.
    struct ShadowSample {
      bool visible = false;
      Color diffuse{0.0f}, specular{0.0f};  // the sun's light, where visible
    };
    std::vector<ShadowSample> shadow(static_cast<size_t>(chunk_width / kBlock) * samples_per_block);
    // Per pixel of the chunk, [row · chunk_width + column]: its first shadow sample and first cached sample.
    std::vector<uint32_t> first_shadow(static_cast<size_t>(kBlock * chunk_width));
    std::vector<size_t> first_cached(first_shadow.size());
    RayPacket<W> packet;
    LaneMask<W> active;
    uint32_t shadow_of[W];
    int lanes = 0;
    uint64_t traced = 0;
    const auto flush = [&] {
      accel.occluded(packet, active);
      for (int lane = 0; lane < lanes; ++lane) shadow[shadow_of[lane]].visible = !packet.occluded(lane);
      traced += static_cast<uint64_t>(lanes);
      active = {};
      lanes = 0;
    };
    // A soft sun's rays of one sample, evaluated together: the sample's record in every lane.
    SurfaceLanes ray_surface;
    ReflectionParams ray_params[kMaxLanes];
    Vec2 ray_u[kMaxLanes];
    LightContribution ray_light[kMaxLanes];
    const int y0 = band * kBlock, y1 = std::min(y0 + kBlock, film.height);
    size_t next = cache.band_begin[static_cast<size_t>(band)];
    for (int cx0 = 0; cx0 < film.width; cx0 += chunk_width) {
      const int cx1 = std::min(cx0 + chunk_width, film.width);
      // The sun's light at each shadow sample, and its shadow rays (the facing test and rays of shade_packet).
      uint32_t e = 0;
      for (int x0 = cx0; x0 < cx1; x0 += kBlock) {
        for (int y = y0; y < y1; ++y) {
          for (int x = x0; x < std::min(x0 + kBlock, cx1); ++x) {
            const size_t pixel = film.index(x, y);
            const size_t local = static_cast<size_t>(y - y0) * chunk_width + (x - cx0);
            first_shadow[local] = e;
            first_cached[local] = next;
            for (int s = 0; s < spp; ++s) {
              if (!cache.covered[pixel * spp + s]) continue;
              const size_t c = next++;
              const CachedSample& cs = cache.samples[c];
              if (!sun.enabled) continue;
              // Each ray has its own direction in the sun's disc: the sun's light now, as shade_packet has it
              // (rather than sample the disc twice), kMaxLanes rays at a time lane-parallel (illuminate_packet).
              for (int lane = 0; lane < std::min(rays, kMaxLanes); ++lane) set_cached_lane(cache, hits, mode, ray_surface, ray_params, lane, c);
              for (int j0 = 0; j0 < rays; j0 += kMaxLanes) {
                const int n = std::min(kMaxLanes, rays - j0);
                shadow_sample_points(sun, rays, static_cast<uint32_t>(x), static_cast<uint32_t>(y),
                                     static_cast<uint32_t>(s), j0, n, 0, render.seed, ray_u);
                illuminate_packet(n, ray_surface, ray_params, sun, ray_u, viewer, mode, ray_light);
                for (int k = 0; k < n; ++k, ++e) {
                  ShadowSample& ss = shadow[e];
                  ss.visible = false;
                  ss.diffuse = ray_light[k].diffuse;
                  ss.specular = ray_light[k].specular;
                  const Vec3 to_light = ray_light[k].at_hit.to_light;
                  if (!(glm::dot(cs.start.facing_normal, to_light) > 0.0f)) continue;  // facing away: no ray
                  packet.set_ray(lanes, sun_shadow_ray(cs.start, to_light));
                  active.lanes[lanes] = -1;
                  shadow_of[lanes] = e;
                  if (++lanes == W) flush();
                }
              }
            }
          }
        }
      }
      if (lanes) flush();

      // The pixels' sums, row by row, into the film.
      for (int y = y0; y < y1; ++y) {
        for (int x = cx0; x < cx1; ++x) {
          const size_t local = static_cast<size_t>(y - y0) * chunk_width + (x - cx0);
          uint32_t se = first_shadow[local];
          const size_t pixel = film.index(x, y);
          uint32_t lit = 0;
          sum_pixel(pixel, first_cached[local], [&](size_t, Color& d, Color& sp, float& v, uint32_t& lit_rays) {
            for (int j = 0; j < rays; ++j, ++se) {
              if (!shadow[se].visible) continue;
              d += shadow[se].diffuse;
              sp += shadow[se].specular;
              v += 1.0f;
              ++lit_rays;
            }
          }, spp, lit);
          if (lit) sunlit[pixel] += lit;
        }
      }
    }
    traced_total += traced;
  };
  arena.execute([&] { tbb::parallel_for(0, bands, band_pixels); });
  shadow_rays += traced_total.load();
}

}  // namespace

SunHoursCounts run_study(Scene& scene, const Accel& accel, const Camera& camera, const std::vector<StudyFrame>& frames,
                         const StudyOptions& options, const StudyFrameSink& sink, StudyStats* stats) {
  validate_study_options(options);
  if (scene.lights.empty() || scene.lights[0].name != kStudySunName ||
      !std::holds_alternative<DirectionalLight>(scene.lights[0].shape)) {
    throw Error("", "study", "the scene has no study sun: call add_study_sun first");
  }
  const auto start = Clock::now();
  const auto seconds_since = [](Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); };
  const std::vector<size_t> mine = slice_frames(frames, options.slice);
  const uint32_t rays_per_sample = sun_rays_per_sample(options);

  SunHoursCounts counts;
  counts.width = options.render.width;
  counts.height = options.render.height;
  counts.spp = static_cast<uint32_t>(options.render.spp);
  counts.shadow_samples = rays_per_sample;
  counts.step_minutes = options.schedule.step_minutes;
  counts.study_frames = static_cast<uint32_t>(frames.size());
  counts.days = study_days(options.schedule);
  counts.slice = options.slice;
  counts.sunlit.assign(counts.pixel_count(), 0);
  counts.covered.assign(counts.pixel_count(), 0);
  StudyStats local_stats;
  StudyStats& st = stats ? *stats : local_stats;
  st = {};

  // Progress: the primary trace counts as one frame's worth of work.
  std::mutex progress_mutex;
  auto last_report = start - std::chrono::seconds(1);
  double last_fraction = 0.0;  // bands report from several threads, not in order: the share never falls
  const int total = static_cast<int>(mine.size());
  const auto report = [&](StudyProgress::Phase phase, int done, double within, bool force) {
    if (!options.progress) return;
    std::lock_guard lock(progress_mutex);
    const auto now = Clock::now();
    if (!force && now - last_report < std::chrono::milliseconds(100)) return;
    last_report = now;
    StudyProgress p;
    p.phase = phase;
    p.frames_done = done;
    p.frames_total = total;
    const double units = phase == StudyProgress::Phase::tracing_primary_hits ? within : 1.0 + done + within;
    p.fraction = phase == StudyProgress::Phase::done ? 1.0 : std::clamp(units / (total + 1.0), last_fraction, 1.0);
    last_fraction = p.fraction;
    p.elapsed_seconds = std::chrono::duration<double>(now - start).count();
    // The ETA from the frames' work so far (a map-only study reports within a group of frames, band by band).
    p.eta_seconds = phase == StudyProgress::Phase::rendering_frames && units > 1.0
                        ? p.elapsed_seconds * (1.0 - p.fraction) / p.fraction
                        : 0.0;
    options.progress(p);
  };

  RenderOptions render = options.render;
  render.aovs.add(Aov::light_visibility);
  render.shading.shadows = true;
  render.cancel = options.cancel;
  const auto cancelled = [&] { return options.cancel && options.cancel->load(std::memory_order_relaxed); };
  if (!sink) render.aovs = AovSet{}.add(Aov::light_visibility);  // nobody looks at the other layers

  // What may be cached, within a quarter of the memory budget: the surface records of the hits with the
  // frames' compact shadow-ray starts, and for frames with images the shading constants too. (The records are
  // counted even where they are rebuilt rather than kept, below: a bound on the safe side.)
  const size_t samples = counts.pixel_count() * counts.spp;
  const double cache_budget =
      0.25 * static_cast<double>(options.max_memory_bytes ? options.max_memory_bytes : default_memory_limit());
  const auto fits = [&](size_t bytes_per_sample) { return static_cast<double>(samples) * bytes_per_sample <= cache_budget; };
  st.kept_surfaces = fits(sizeof(SurfacePoint) + cache_bytes_per_sample(false, 0, 0));
  const bool hard_sun = !is_area_light(study_sun_light(StudyFrame{}, options));  // every frame's sun alike
  // Frames with images re-shade the sun alone when the cache holds everything else; ambient occlusion and
  // occluder ids (closest-hit sun rays) are left to the full shading.
  st.sun_only_shading = sink && render.shading.ao_samples == 0 && !render.aovs.has(Aov::light_occluder) &&
                        fits(sizeof(SurfacePoint) + cache_bytes_per_sample(true, scene.lights.size() - 1,
                                                                           hard_sun ? evaluation_points(render.shading.mode) : 0));
  const bool shade = static_cast<bool>(sink) || !st.kept_surfaces;
  st.shaded_frames = shade;

  // The camera and the geometry do not move: the primary hits, once.
  report(StudyProgress::Phase::tracing_primary_hits, 0, 0.0, true);
  RenderOptions trace = render;
  trace.progress = [&](const RenderProgress& p) {
    report(StudyProgress::Phase::tracing_primary_hits, 0, double(p.tiles_done) / std::max<size_t>(1, p.tiles_total), false);
  };
  const auto trace_start = Clock::now();
  // The hits' surface records are kept where frames read them: frames shaded in full, and re-shading by Gouraud
  // or flat shading (the triangle's vertices). A map and Phong re-shading read only the cache, so there the records
  // are rebuilt as the cache is built, and the first frame renders from the hits: up to three passes of 30-40 ns of
  // CPU a sample, against 180 bytes a sample first touched, written and read back (memory this VM charges about
  // 1.5 ms a MB for when the process has not touched it lately).
  const bool frames_read_records = shade && !(st.sun_only_shading && render.shading.mode == ShadingMode::phong);
  PrimaryHits hits = trace_primary_hits(scene, accel, camera, trace, st.kept_surfaces && frames_read_records);
  st.primary_rays = samples;
  for (size_t p = 0; p < counts.pixel_count(); ++p) {
    uint32_t covered = 0;
    for (uint32_t s = 0; s < counts.spp; ++s) covered += hits.hits[p * counts.spp + s].instance != kNoId ? 1u : 0u;
    counts.covered[p] = covered;
  }

  // What every frame shares: the samples' shadow-ray starts, and for sun-only shading the materials and the
  // scene's own lights.
  tbb::task_arena arena(render.threads > 0 ? render.threads : tbb::task_arena::automatic);
  const bool wide = Accel::native_packet_width() == 16 && render.packet_width != 8;
  const int bands = band_count(counts.height);
  const PrimaryRays rays{scene, hits, prepare_camera(camera, render.width, render.height), render};
  const Viewer viewer = viewer_of(rays.camera);
  SunCache cache;
  if (!shade || st.sun_only_shading) {
    cache_samples(rays, render.shading.mode, arena, cache);
    if (st.sun_only_shading) {
      if (wide) {
        cache_shading<16>(scene, accel, rays, render, viewer, arena, cache, st.shadow_rays);
      } else {
        cache_shading<8>(scene, accel, rays, render, viewer, arena, cache, st.shadow_rays);
      }
    }
  }
  st.trace_seconds = seconds_since(trace_start);

  // Per frame: the sun, the sky, the cached hits shaded into one reused film, the sunlit samples tallied;
  // without a sink (no images), only the sun's shadow rays are traced.
  const Color own_ambient = options.keep_lights ? scene.ambient : Color(0.0f);
  const Color background = render.background.value_or(scene.background);
  const uint32_t samples_per_pixel = counts.samples_per_pixel();
  Film film;
  // Frames re-shaded for the sun alone: their suns' visibility, traced ahead for frames [visibility_first,
  // visibility_end), per frame with the sun up a slot of visibility_stride bytes (shade_sun_frame's `visible`).
  std::vector<uint8_t> visibility;
  std::vector<int> visibility_slot;  // [k − visibility_first]: the frame's slot, or −1 (the sun is down)
  int visibility_first = 0, visibility_end = 0;
  size_t visibility_stride = 0;
  std::vector<uint32_t> group_sunlit;  // a map-only group's tallies, until the group is done
  std::vector<uint8_t> film_lit;       // hard-sun frames: per cached sample, the sun reached it in the film's frame
  // A hard sun's sunlit samples, of frames [tallied, end) of the visibility group once they are shaded, into the
  // counts (not as each frame is shaded: a pass per group over the per-pixel counts, not one per frame).
  int tallied = 0;
  const auto tally_shaded = [&](int end) {
    std::vector<const uint8_t*> rows;
    for (int g = std::max(tallied, visibility_first); g < std::min(end, visibility_end); ++g) {
      const int slot = visibility_slot[static_cast<size_t>(g - visibility_first)];
      if (slot >= 0) rows.push_back(visibility.data() + static_cast<size_t>(slot) * visibility_stride);
    }
    tallied = std::max(tallied, end);
    if (rows.empty()) return;
    arena.execute([&] {
      tbb::parallel_for(0, bands, [&](int band) {  // a band's samples are its pixels'
        const size_t band_end = cache.band_begin[static_cast<size_t>(band) + 1];
        for (size_t c = cache.band_begin[static_cast<size_t>(band)]; c < band_end; ++c) {
          uint32_t n = 0;
          for (const uint8_t* row : rows) n += row[c];
          counts.sunlit[cache.pixel_of[c]] += n;
        }
      });
    });
  };
  // trace_sun_rays at the machine's packet width; false when cancelled. No suns: nothing to trace.
  const auto trace_suns = [&](const std::vector<Light>& suns, const auto& seen, const auto& band_done) {
    if (suns.empty()) return true;
    return wide ? trace_sun_rays<16>(cache, suns, accel, counts.width, render.seed, bands, arena, seen, cancelled,
                                     band_done, st.shadow_rays)
                : trace_sun_rays<8>(cache, suns, accel, counts.width, render.seed, bands, arena, seen, cancelled,
                                    band_done, st.shadow_rays);
  };
  for (int k = 0; k < total; ++k) {
    if (cancelled()) {
      st.cancelled = true;
      break;
    }
    const StudyFrame& frame = frames[mine[k]];
    scene.lights[0] = study_sun_light(frame, options);
    render.shading.ambient_light = own_ambient + (frame.sun_up ? options.sky_ambient : Color(0.0f));
    if (!shade) {
      // No images wanted: only the sun's shadow rays, of up to kFrameGroup frames together.
      const auto frame_start = Clock::now();
      const int group_begin = k, group_end = k + next_group_size(total - k, kFrameGroup);
      std::vector<Light> suns;
      for (int g = group_begin; g < group_end; ++g) {
        if (frames[mine[g]].sun_up) suns.push_back(study_sun_light(frames[mine[g]], options));
      }
      const auto band_done = [&](double share) {
        report(StudyProgress::Phase::rendering_frames, group_begin, share * (group_end - group_begin), false);
      };
      // The group's tallies apart, so that a cancelled group adds nothing to the counts.
      group_sunlit.assign(counts.pixel_count(), 0);
      const auto seen = [&](size_t, uint32_t pixel, size_t, bool visible) { group_sunlit[pixel] += visible ? 1u : 0u; };
      const bool done = trace_suns(suns, seen, band_done);
      st.frames_seconds += seconds_since(frame_start);
      if (!done) {
        st.cancelled = true;
        break;
      }
      if (!suns.empty()) {
        for (size_t p = 0; p < counts.pixel_count(); ++p) counts.sunlit[p] += group_sunlit[p];
      }
      counts.frames += static_cast<uint32_t>(group_end - group_begin);
      counts.sun_up_frames += static_cast<uint32_t>(suns.size());
      k = group_end - 1;  // the loop's ++k moves on to the next group
      scene.lights[0] = study_sun_light(frames[mine[k]], options);  // the last frame's, as frame by frame
      report(StudyProgress::Phase::rendering_frames, group_end, 0.0, group_end == total);
      continue;
    }
    render.progress = [&, k](const RenderProgress& p) {
      report(StudyProgress::Phase::rendering_frames, k, double(p.tiles_done) / std::max<size_t>(1, p.tiles_total), false);
    };
    const auto frame_start = Clock::now();
    if (st.sun_only_shading && k > 0) {
      // A hard sun's shadow rays of this frame and the next ones are traced together; a soft sun's are traced
      // as its frame is shaded (each ray's direction is its illuminate()'s, which a frame evaluates anyway).
      const bool trace_ahead = hard_sun;
      if (trace_ahead && cache.packet_begin.empty()) prepare_sun_lanes(hits, render.shading.mode, viewer, arena, cache);
      if (trace_ahead && k >= visibility_end) {
        tally_shaded(visibility_end);  // before the group's visibility is overwritten
        const size_t per_frame = std::max<size_t>(1, cache.samples.size());
        const int most = static_cast<int>(std::clamp<size_t>(kVisibilityBytes / per_frame, 1, kFrameGroup));
        visibility_first = k;
        visibility_end = k + next_group_size(total - k, most);
        std::vector<Light> suns;
        visibility_slot.assign(static_cast<size_t>(visibility_end - k), -1);
        for (int g = k; g < visibility_end; ++g) {
          const Light sun = study_sun_light(frames[mine[g]], options);
          if (!sun.enabled) continue;
          visibility_slot[static_cast<size_t>(g - k)] = static_cast<int>(suns.size());
          suns.push_back(sun);
        }
        visibility_stride = per_frame;
        assign_on_huge_pages(visibility, suns.size() * per_frame, 0);
        const auto seen = [&](size_t f, uint32_t, size_t shadow, bool visible) {
          visibility[f * per_frame + shadow] = visible ? 1 : 0;
        };
        // Frame k's progress: its share of the group's rays as half of its work.
        const auto band_done = [&, k](double share) { report(StudyProgress::Phase::rendering_frames, k, 0.5 * share, false); };
        if (!trace_suns(suns, seen, band_done)) {
          st.cancelled = true;
          break;
        }
      }
      // The first frame's full shading left every layer that does not change in the film. A night frame after
      // a night frame is the film as it is: no sun, and the same ambient light.
      const int slot = trace_ahead ? visibility_slot[static_cast<size_t>(k - visibility_first)] : -1;
      const uint8_t* visible = slot < 0 ? nullptr : visibility.data() + static_cast<size_t>(slot) * visibility_stride;
      if (frame.sun_up || frames[mine[k - 1]].sun_up) {
        const bool same_ambient = frame.sun_up == frames[mine[k - 1]].sun_up;  // the sky's ambient is on by day
        if (wide) {
          shade_sun_frame<16>(cache, hits, scene.lights[0], visible, accel, render, viewer, background,
                              *render.shading.ambient_light, same_ambient, bands, arena, film, film_lit, counts.sunlit,
                              st.shadow_rays);
        } else {
          shade_sun_frame<8>(cache, hits, scene.lights[0], visible, accel, render, viewer, background,
                             *render.shading.ambient_light, same_ambient, bands, arena, film, film_lit, counts.sunlit,
                             st.shadow_rays);
        }
      }
      ++counts.frames;
      counts.sun_up_frames += frame.sun_up ? 1 : 0;
    } else {
      RenderStats rs;
      render_hits(scene, &accel, camera, render, hits, film, &rs);
      if (rs.cancelled) {
        st.cancelled = true;
        break;
      }
      st.shadow_rays += rs.shadow_rays;
      ++counts.frames;
      if (frame.sun_up) {
        ++counts.sun_up_frames;
        const float* visibility = film.light_visibility.data();  // light 0, the sun, comes first
        for (size_t p = 0; p < counts.pixel_count(); ++p) {
          counts.sunlit[p] += visible_sample_count(visibility[p], samples_per_pixel);
        }
      }
      if (st.sun_only_shading && hard_sun) {  // the samples the sun may reach in this film (a pixel's, if any does)
        assign_on_huge_pages(film_lit, cache.samples.size(), 0);
        const float* visibility = film.light_visibility.data();
        for (size_t c = 0; c < cache.samples.size(); ++c) {
          film_lit[c] = frame.sun_up && visibility[cache.samples[c].pixel] > 0.0f ? 1 : 0;
        }
      }
    }
    st.frames_seconds += seconds_since(frame_start);
    if (sink) {
      const auto sink_start = Clock::now();
      sink(frame, film);
      st.sink_seconds += seconds_since(sink_start);
    }
    report(StudyProgress::Phase::rendering_frames, k + 1, 0.0, k + 1 == total);
  }
  if (hard_sun) tally_shaded(static_cast<int>(counts.frames));  // the last group's frames done (counts.frames of them)
  report(StudyProgress::Phase::done, counts.frames, 0.0, true);
  return counts;
}

struct FrameWriter::State {
  using Writer = std::function<void(const Film&)>;
  std::vector<Film> films;          // the buffers
  std::vector<size_t> free_films;   // indices of buffers no write uses
  std::deque<std::pair<Writer, size_t>> queue;  // writes handed over, not yet started
  bool closing = false;
  std::exception_ptr error;         // the first write error
  std::mutex mutex;
  std::condition_variable changed;  // a buffer came free, a write came in, or closing
  std::vector<std::thread> threads;

  void work() {
    std::unique_lock lock(mutex);
    for (;;) {
      changed.wait(lock, [&] { return !queue.empty() || closing; });
      if (queue.empty()) return;  // closing, nothing left
      Writer writer = std::move(queue.front().first);
      const size_t film = queue.front().second;
      queue.pop_front();
      const bool skip = static_cast<bool>(error);  // after an error, writes are dropped
      lock.unlock();
      std::exception_ptr failure;
      if (!skip) {
        try {
          writer(films[film]);
        } catch (...) {
          failure = std::current_exception();
        }
      }
      lock.lock();
      if (failure && !error) error = failure;
      free_films.push_back(film);
      changed.notify_all();
    }
  }

  void close() {
    {
      std::lock_guard lock(mutex);
      closing = true;
    }
    changed.notify_all();
    for (std::thread& t : threads) {
      if (t.joinable()) t.join();
    }
  }
};

FrameWriter::FrameWriter(int threads, int slots) : state_(std::make_unique<State>()) {
  if (threads < 1 || slots < 1) throw Error("", "frame writer", "needs threads >= 1 and slots >= 1");
  state_->films.resize(static_cast<size_t>(slots));
  for (size_t i = 0; i < state_->films.size(); ++i) state_->free_films.push_back(i);
  for (int t = 0; t < threads; ++t) state_->threads.emplace_back([s = state_.get()] { s->work(); });
}

FrameWriter::~FrameWriter() { state_->close(); }

void FrameWriter::write(const Film& film, std::function<void(const Film&)> writer) {
  State& s = *state_;
  std::unique_lock lock(s.mutex);
  if (s.closing) throw Error("", "frame writer", "write after finish");
  s.changed.wait(lock, [&] { return !s.free_films.empty() || s.error; });
  if (s.error) std::rethrow_exception(s.error);
  const size_t slot = s.free_films.back();
  s.free_films.pop_back();
  lock.unlock();
  s.films[slot] = film;  // a copy: the study reuses its film for the next frame (the buffer's memory is reused)
  lock.lock();
  s.queue.emplace_back(std::move(writer), slot);
  s.changed.notify_all();
}

void FrameWriter::finish() {
  state_->close();
  if (state_->error) std::rethrow_exception(state_->error);
}

SunHoursCounts merge_sun_hours(const std::vector<SunHoursCounts>& parts, const std::vector<std::string>& names) {
  const auto name = [&](size_t i) { return i < names.size() ? names[i] : "part " + std::to_string(i + 1); };
  if (parts.empty()) throw Error("", "merge", "no parts to merge");
  const SunHoursCounts& a = parts.front();
  std::vector<int> seen(static_cast<size_t>(std::max(1, a.slice.count)), 0);
  for (size_t i = 0; i < parts.size(); ++i) {
    const SunHoursCounts& b = parts[i];
    if (b.study_hash != a.study_hash) {
      throw Error(name(i), "", fmt::format("belongs to another study than {} (study hash {} vs {})", name(0),
                                           hex64(b.study_hash), hex64(a.study_hash)));
    }
    if (b.width != a.width || b.height != a.height || b.spp != a.spp || b.shadow_samples != a.shadow_samples ||
        b.step_minutes != a.step_minutes || b.study_frames != a.study_frames || b.days != a.days ||
        b.slice.count != a.slice.count || b.covered != a.covered || b.sunlit.size() != a.sunlit.size()) {
      throw Error(name(i), "", "has the study's hash but not its image size, samples or coverage");
    }
    if (b.slice.index < 1 || b.slice.index > b.slice.count) throw Error(name(i), "", "has no valid slice number");
    if (++seen[static_cast<size_t>(b.slice.index - 1)] > 1) {
      throw Error(name(i), "", fmt::format("slice {}/{} is given twice", b.slice.index, b.slice.count));
    }
  }
  for (size_t k = 0; k < seen.size(); ++k) {
    if (!seen[k]) throw Error("", "merge", fmt::format("slice {}/{} is missing", k + 1, a.slice.count));
  }
  SunHoursCounts merged = a;
  merged.slice = {1, 1};
  merged.frames = 0;
  merged.sun_up_frames = 0;
  std::vector<uint64_t> sum(a.sunlit.size(), 0);
  for (const SunHoursCounts& part : parts) {
    merged.frames += part.frames;
    merged.sun_up_frames += part.sun_up_frames;
    for (size_t p = 0; p < sum.size(); ++p) sum[p] += part.sunlit[p];
  }
  if (merged.frames != merged.study_frames) {
    throw Error("", "merge", fmt::format("the parts hold {} of the study's {} frames", merged.frames, merged.study_frames));
  }
  for (size_t p = 0; p < sum.size(); ++p) merged.sunlit[p] = static_cast<uint32_t>(sum[p]);  // bounded: static_assert
  return merged;
}

namespace {

constexpr const char* kSunHoursKind = "phongrt sun hours";

std::string slice_text(const FrameSlice& s) { return fmt::format("{}/{}", s.index, s.count); }

}  // namespace

void write_sun_hours_exr(const std::string& path, const SunHoursCounts& c) {
  const size_t n = c.pixel_count();
  if (c.width < 1 || c.height < 1 || c.sunlit.size() != n || c.covered.size() != n) {
    throw Error(path, "", "the sun-hours tallies do not match their image size", ErrorKind::output);
  }
  std::vector<float> sun(n), shadow(n);
  for (size_t p = 0; p < n; ++p) {
    sun[p] = static_cast<float>(sun_hours(c, p));
    shadow[p] = static_cast<float>(shadow_hours(c, p));
  }
  write_atomically(path, [&](const std::string& temp) {
    Imf::Header header(c.width, c.height);
    header.compression() = Imf::ZIP_COMPRESSION;
    const std::pair<const char*, std::string> attributes[] = {
        {"kind", kSunHoursKind},
        {"version", std::string(version())},
        {"study_hash", hex64(c.study_hash)},
        {"study", c.study_description},
        {"slice", slice_text(c.slice)},
        {"frames", std::to_string(c.frames)},
        {"sun_up_frames", std::to_string(c.sun_up_frames)},
        {"study_frames", std::to_string(c.study_frames)},
        {"days", std::to_string(c.days)},
        {"spp", std::to_string(c.spp)},
        {"shadow_samples", std::to_string(c.shadow_samples)},
        {"step_minutes", std::to_string(c.step_minutes)},
        {"daylight_hours", fmt::format("{}", daylight_hours(c))},
    };
    for (const auto& [key, value] : attributes) header.insert(std::string("phongrt:") + key, Imf::StringAttribute(value));
    Imf::FrameBuffer frame;
    const size_t row = sizeof(float) * static_cast<size_t>(c.width);
    const auto add = [&](const char* name, Imf::PixelType type, const void* data) {
      header.channels().insert(name, Imf::Channel(type));
      frame.insert(name, Imf::Slice(type, static_cast<char*>(const_cast<void*>(data)), sizeof(float), row));
    };
    add("sun_hours", Imf::FLOAT, sun.data());
    add("shadow_hours", Imf::FLOAT, shadow.data());
    add("sunlit_samples", Imf::UINT, c.sunlit.data());
    add("covered_samples", Imf::UINT, c.covered.data());
    try {
      Imf::OutputFile file(temp.c_str(), header);
      file.setFrameBuffer(frame);
      file.writePixels(c.height);
    } catch (const std::exception& e) {
      throw Error(path, "", std::string("cannot write: ") + e.what(), ErrorKind::output);
    }
  });
}

SunHoursCounts read_sun_hours_exr(const std::string& path) {
  SunHoursCounts c;
  try {
    Imf::InputFile file(path.c_str());
    const Imf::Header& header = file.header();
    const auto text = [&](const char* key) -> std::string {
      const auto* a = header.findTypedAttribute<Imf::StringAttribute>(std::string("phongrt:") + key);
      if (!a) throw Error(path, key, "is not a phongrt sun-hours file (no phongrt:" + std::string(key) + ")");
      return a->value();
    };
    const auto number = [&](const char* key, uint64_t max) -> uint64_t {
      const std::string s = text(key);
      uint64_t v = 0;
      const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
      if (ec != std::errc() || end != s.data() + s.size() || v > max) {
        throw Error(path, std::string("phongrt:") + key, "bad value '" + s + "'");
      }
      return v;
    };
    if (text("kind") != kSunHoursKind) throw Error(path, "phongrt:kind", "is not a phongrt sun-hours file");
    const std::string hash = text("study_hash");
    uint64_t h = 0;
    const auto [hend, hec] = std::from_chars(hash.data(), hash.data() + hash.size(), h, 16);
    if (hash.size() != 16 || hec != std::errc() || hend != hash.data() + hash.size()) {
      throw Error(path, "phongrt:study_hash", "bad value '" + hash + "'");
    }
    c.study_hash = h;
    c.study_description = text("study");
    const std::string slice = text("slice");
    const size_t slash = slice.find('/');
    int index = 0, count = 0;
    const char* sb = slice.data();
    if (slash == std::string::npos || std::from_chars(sb, sb + slash, index).ptr != sb + slash ||
        std::from_chars(sb + slash + 1, sb + slice.size(), count).ptr != sb + slice.size() || count < 1 ||
        count > kMaxStudyFrames || index < 1 || index > count) {
      throw Error(path, "phongrt:slice", "bad value '" + slice + "'");
    }
    c.slice = {index, count};
    c.study_frames = static_cast<uint32_t>(number("study_frames", kMaxStudyFrames));
    c.frames = static_cast<uint32_t>(number("frames", c.study_frames));
    c.sun_up_frames = static_cast<uint32_t>(number("sun_up_frames", c.frames));
    c.days = static_cast<int>(number("days", 366 * 100 + 1));
    c.spp = static_cast<uint32_t>(number("spp", kMaxStudySamplesPerPixel));
    c.shadow_samples = static_cast<uint32_t>(number("shadow_samples", kMaxStudySamplesPerPixel));
    c.step_minutes = static_cast<int>(number("step_minutes", 1440));
    if (c.spp < 1 || c.shadow_samples < 1 || c.step_minutes < 1 || c.spp * c.shadow_samples > kMaxStudySamplesPerPixel) {
      throw Error(path, "", "bad sample counts or time step in the header");
    }
    const Imath::Box2i window = header.dataWindow();
    if (window.min.x != 0 || window.min.y != 0 || window.max.x < 0 || window.max.y < 0 ||
        window.max.x >= kMaxImageSide || window.max.y >= kMaxImageSide ||
        int64_t(window.max.x + 1) * (window.max.y + 1) > kMaxImagePixels) {
      throw Error(path, "", "bad data window");
    }
    c.width = window.max.x + 1;
    c.height = window.max.y + 1;
    for (const char* name : {"sunlit_samples", "covered_samples"}) {
      const Imf::Channel* channel = header.channels().findChannel(name);
      if (!channel || channel->type != Imf::UINT || channel->xSampling != 1 || channel->ySampling != 1) {
        throw Error(path, name, "missing or not a full-resolution UINT channel");
      }
    }
    c.sunlit.assign(c.pixel_count(), 0);
    c.covered.assign(c.pixel_count(), 0);
    Imf::FrameBuffer frame;
    const size_t row = sizeof(uint32_t) * static_cast<size_t>(c.width);
    frame.insert("sunlit_samples", Imf::Slice(Imf::UINT, reinterpret_cast<char*>(c.sunlit.data()), sizeof(uint32_t), row));
    frame.insert("covered_samples", Imf::Slice(Imf::UINT, reinterpret_cast<char*>(c.covered.data()), sizeof(uint32_t), row));
    file.setFrameBuffer(frame);
    file.readPixels(window.min.y, window.max.y);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(path, "", std::string("cannot read sun hours: ") + e.what());
  }
  // The tallies must be possible: no pixel lit more often than it has samples in daylight.
  for (size_t p = 0; p < c.pixel_count(); ++p) {
    if (c.covered[p] > c.spp || uint64_t(c.sunlit[p]) > uint64_t(c.covered[p]) * c.shadow_samples * c.sun_up_frames) {
      throw Error(path, fmt::format("pixel ({}, {})", p % c.width, p / c.width), "impossible sample counts");
    }
  }
  return c;
}

LegendInfo write_sun_hours_png(const std::string& path, const SunHoursCounts& c, ColorMap map) {
  const size_t n = c.pixel_count();
  if (c.width < 1 || c.height < 1 || c.sunlit.size() != n || c.covered.size() != n || c.spp < 1) {
    throw Error(path, "", "the sun-hours tallies do not match their image size", ErrorKind::output);
  }
  const double daylight = daylight_hours(c);

  // The map: the share of its daylight that the seen surface spends in sun, weighted by the pixel's coverage.
  ColorMappedImage image{c.width, c.height, std::vector<float>(n, 0.0f), std::vector<float>(n, 0.0f)};
  for (size_t p = 0; p < n; ++p) {
    const uint64_t daylight_samples = uint64_t(c.covered[p]) * c.shadow_samples * c.sun_up_frames;
    image.values[p] = daylight_samples ? static_cast<float>(double(c.sunlit[p]) / double(daylight_samples)) : 0.0f;
    image.weights[p] = static_cast<float>(c.covered[p]) / static_cast<float>(c.spp);
  }

  // The legend in hours, 0 h to the daylight hours, with the longest title that fits.
  LegendOptions legend;
  legend.color_map = map;
  legend.scale_max = daylight > 0.0 ? daylight : 1.0;
  legend.unit = "h";
  const std::string days = c.days > 1 ? fmt::format(" over {} days", c.days) : std::string();
  const std::string days_short = c.days > 1 ? fmt::format(", {} days", c.days) : std::string();
  if (daylight > 0.0) {
    legend.captions = {fmt::format("hours in direct sun{}, of {:g} h of daylight", days, daylight),
                       fmt::format("hours in sun{}, of {:g} h of daylight", days, daylight),
                       fmt::format("sun hours{}, of {:g} h", days_short, daylight), "sun hours"};
  } else {
    legend.captions = {"no daylight in this study", "no daylight"};
  }
  legend.metadata = {{"phongrt:study_hash", hex64(c.study_hash)},
                     {"phongrt:daylight_hours", fmt::format("{}", daylight)}};
  return write_color_mapped_image(path, image, legend);
}

std::string study_frame_path(const std::string& pattern, const StudyFrame& frame) {
  const CivilTime& t = frame.local;
  const std::string timestamp =
      fmt::format("{:04d}-{:02d}-{:02d}T{:02d}{:02d}", t.year, t.month, t.day, t.hour, t.minute);
  std::string out;
  bool named = false;
  for (size_t i = 0; i < pattern.size(); ++i) {
    if (pattern.compare(i, 11, "{timestamp}") == 0) {
      out += timestamp;
      i += 10;
      named = true;
    } else if (pattern[i] == '%') {
      if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
        out += '%';
        ++i;
        continue;
      }
      // %d or %0Nd, N ≤ 9.
      size_t j = i + 1;
      int width = 0;
      if (j < pattern.size() && pattern[j] == '0') {
        ++j;
        if (j < pattern.size() && pattern[j] >= '1' && pattern[j] <= '9') width = pattern[j++] - '0';
      }
      if (j >= pattern.size() || pattern[j] != 'd') {
        throw Error("", "frame names", "unsupported '%' in '" + pattern + "' (use %d, %05d or {timestamp})");
      }
      out += fmt::format("{:0{}d}", frame.index, width);
      i = j;
      named = true;
    } else {
      out += pattern[i];
    }
  }
  if (!named) throw Error("", "frame names", "the pattern '" + pattern + "' needs {timestamp} or a %d frame number");
  return out;
}

void check_study_frame_paths(const std::string& pattern, const std::vector<StudyFrame>& frames) {
  // Frames are written only inside the study's folder (subfolders allowed).
  const std::filesystem::path relative(pattern);
  const bool climbs = std::any_of(relative.begin(), relative.end(), [](const auto& part) { return part == ".."; });
  if (relative.is_absolute() || relative.has_root_name() || climbs) {
    throw Error("", "--name " + pattern, "frame names must stay inside the output folder (no absolute path, no '..')");
  }
  std::set<std::string> paths;
  for (const StudyFrame& f : frames) {
    if (!paths.insert(study_frame_path(pattern, f)).second) {
      throw Error("", "frame names", "the pattern '" + pattern + "' names two frames " + study_frame_path(pattern, f));
    }
  }
}

std::string study_frame_time(const StudyFrame& frame) {
  const CivilTime t = civil_from_utc(frame.utc, frame.utc_offset_seconds);
  const int offset_minutes = frame.utc_offset_seconds / 60;
  const int a = std::abs(offset_minutes);
  return fmt::format("{:04d}-{:02d}-{:02d}T{:02d}:{:02d}:{:02d}{}{:02d}:{:02d}", t.year, t.month, t.day, t.hour,
                     t.minute, static_cast<int>(std::floor(t.second + 1e-6)), offset_minutes < 0 ? '-' : '+', a / 60,
                     a % 60);
}

std::string sun_csv(const std::vector<StudyFrame>& frames) {
  std::string out = "frame,time,azimuth_deg,elevation_deg\n";
  for (const StudyFrame& f : frames) {
    out += fmt::format("{},{},{:.6f},{:.6f}\n", f.index, study_frame_time(f), f.sun.azimuth_deg, f.sun.elevation_deg);
  }
  return out;
}

std::vector<std::pair<std::string, std::string>> study_frame_metadata(const StudyFrame& frame, const RenderRecord& record) {
  std::vector<std::pair<std::string, std::string>> metadata = render_metadata(record);
  const CivilTime u = civil_from_utc(frame.utc);
  metadata.emplace_back("study_frame", std::to_string(frame.index));
  metadata.emplace_back("time", study_frame_time(frame));
  metadata.emplace_back("time_utc", fmt::format("{:04d}-{:02d}-{:02d}T{:02d}:{:02d}:{:02d}Z", u.year, u.month, u.day,
                                                u.hour, u.minute, static_cast<int>(std::floor(u.second + 1e-6))));
  metadata.emplace_back("sun_azimuth_deg", fmt::format("{:.6f}", frame.sun.azimuth_deg));
  metadata.emplace_back("sun_elevation_deg", fmt::format("{:.6f}", frame.sun.elevation_deg));
  metadata.emplace_back("sun_up", frame.sun_up ? "true" : "false");
  return metadata;
}

}  // namespace phongrt
